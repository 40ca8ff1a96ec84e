# The software of every rule (`snakemake --software-deployment-method conda`): this repository, installed.
channels: [conda-forge]
dependencies:
  - python=3.11
  - pip
  - pip: ["-e ../.."]
