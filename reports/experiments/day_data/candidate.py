"""Write a candidate params file: params.yaml with one preset's condition physics overridden.

usage: candidate.py <out.yaml> <dataset> <condition> key=value [key=value ...]   (values parsed as YAML)
"""
import sys

import yaml

out, dataset, condition, *pairs = sys.argv[1:]
params = yaml.safe_load(open("params.yaml"))
knobs = params["world"]["presets"][dataset].setdefault("physics", {}).setdefault(condition, {})
for pair in pairs:
    key, value = pair.split("=", 1)
    knobs[key] = yaml.safe_load(value)
yaml.safe_dump(params, open(out, "w"), sort_keys=False)
print(f"{out}: world.presets.{dataset}.physics.{condition} = {knobs}")
