"""`precision: auto` picks bf16 only where the hardware has it, and the autocast helper follows the name."""

import pytest
import torch

from syn2real import precision


@pytest.mark.parametrize("flags, expected", [
    (frozenset({"avx2", "fma"}), "fp32"),                      # AMD EPYC / older Xeon: no bf16 convolutions
    (frozenset({"avx512f", "avx512_bf16"}), "bf16"),            # Cooper Lake, Zen 4
    (frozenset({"avx512f", "amx_bf16", "amx_tile"}), "bf16"),   # Sapphire Rapids
    (frozenset(), "fp32"),                                     # no /proc/cpuinfo (macOS)
])
def test_auto_on_cpu_follows_the_flags(flags, expected):
    assert precision.resolve("auto", "cpu", flags) == expected


@pytest.mark.parametrize("name", ["fp32", "bf16", "fp16"])
def test_explicit_names_pass_through(name):
    assert precision.resolve(name, "cpu", frozenset()) == name


def test_unknown_name_is_an_error():
    with pytest.raises(ValueError, match="fp8"):
        precision.resolve("fp8", "cpu")


def test_cpu_flags_reads_the_flags_line(tmp_path):
    info = tmp_path / "cpuinfo"
    info.write_text("processor\t: 0\nmodel name\t: X\nflags\t\t: fpu sse avx2 amx_bf16\n\nprocessor\t: 1\n")
    precision.cpu_flags.cache_clear()
    try:
        assert precision.cpu_flags(str(info)) == frozenset({"fpu", "sse", "avx2", "amx_bf16"})
        assert precision.cpu_flags(str(tmp_path / "missing")) == frozenset()
    finally:
        precision.cpu_flags.cache_clear()


def test_autocast_dtype_follows_the_name():
    a = torch.randn(4, 4)
    with precision.autocast("cpu", "fp32"):
        assert (a @ a).dtype == torch.float32
    with precision.autocast("cpu", "bf16"):
        assert (a @ a).dtype == torch.bfloat16
    with precision.autocast("cpu", "auto"):
        expected = torch.bfloat16 if precision.native_bf16("cpu") else torch.float32
        assert (a @ a).dtype == expected
