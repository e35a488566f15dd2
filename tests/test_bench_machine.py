"""The machine line of a results file names the CPU and its widest SIMD extension: records
computed with other SIMD code paths may differ in rounding."""

from __future__ import annotations

import platform
from pathlib import Path

from tactofind.bench.provenance import cpu_model, provenance


def test_cpu_model_names_the_cpu_and_its_widest_simd(tmp_path):
    info = tmp_path / "cpuinfo"
    info.write_text("processor\t: 0\nmodel name\t: Example CPU 9000\n"
                    "flags\t\t: fpu sse4_2 fma avx2\nprocessor\t: 1\n")
    assert cpu_model(info) == f"{platform.machine()}, Example CPU 9000, avx2"
    info.write_text("model name\t: Old CPU\nflags\t\t: fpu mmx\n")
    assert cpu_model(info).endswith("Old CPU, no SIMD flags listed")


def test_without_cpuinfo_the_architecture_is_named(tmp_path):
    assert cpu_model(tmp_path / "missing") == (platform.processor() or platform.machine())


def test_the_machine_line_names_this_cpu():
    machine = next(line for line in provenance("s", 1.0, "w") if line.startswith("- machine:"))
    assert platform.machine() in machine
    cpuinfo = Path("/proc/cpuinfo")
    if cpuinfo.exists():
        names = [line.split(":", 1)[1].strip() for line in cpuinfo.read_text().splitlines()
                 if line.startswith("model name")]
        if names:
            assert names[0] in machine, machine
