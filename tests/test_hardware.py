"""What a run records about its host, read from /proc/cpuinfo's text."""

from __future__ import annotations

import platform
from pathlib import Path

from inducenav.hardware import MATMUL_FLAGS, cpu_flags, cpu_model, host

# Two processors of one name, one with AVX512-BF16 (where `model.precision=auto` gives bfloat16)
# and one without: the name alone cannot tell their runs apart.
CPUINFO = """processor\t: 0
vendor_id\t: AuthenticAMD
model name\t: AMD EPYC
flags\t\t: fpu sse2 avx avx2 avx512f avx512bw {extra}
bogomips\t: 4800.00

processor\t: 1
model name\t: AMD EPYC
flags\t\t: fpu sse2 avx avx2 avx512f avx512bw {extra}
"""


def write(tmp_path: Path, extra: str) -> Path:
    path = tmp_path / "cpuinfo"
    path.write_text(CPUINFO.format(extra=extra))
    return path


def test_the_model_name_is_read_from_cpuinfo(tmp_path):
    assert cpu_model(write(tmp_path, "")) == "AMD EPYC"


def test_flags_tell_apart_two_hosts_of_one_processor_name(tmp_path):
    assert cpu_flags(write(tmp_path, "")) == ["avx2", "avx512f"]
    assert cpu_flags(write(tmp_path, "avx512_bf16 avx512vnni")) == ["avx2", "avx512f", "avx512_bf16"]


def test_flags_come_in_matmul_flags_order_and_only_those(tmp_path):
    # amx flags listed before avx2 in the file still come out in MATMUL_FLAGS' order
    path = tmp_path / "cpuinfo"
    path.write_text("model name\t: Intel(R) Xeon(R)\nflags\t: amx_bf16 amx_tile avx512_bf16 avx512f avx2 sse4_2\n")
    assert cpu_flags(path) == list(MATMUL_FLAGS)
    # "avx512_bf16" is a flag of its own, not a match inside a longer name
    path.write_text("flags\t: avx512_bf16x\n")
    assert cpu_flags(path) == []


def test_no_cpuinfo_gives_no_flags(tmp_path):
    assert cpu_flags(tmp_path / "missing") == []
    assert cpu_model(tmp_path / "missing") == platform.processor()


def test_host_records_this_machine_with_the_readers_above():
    record = host()
    assert set(record) == {"platform", "hostname", "cpu", "cpu_flags", "cpu_count", "python"}
    assert record["platform"] == platform.platform()
    assert record["hostname"] == platform.node()
    assert record["python"] == platform.python_version()
    assert record["cpu"] == cpu_model()
    assert record["cpu_flags"] == cpu_flags()
    assert isinstance(record["cpu_count"], int) and record["cpu_count"] >= 1
