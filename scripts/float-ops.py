#!/usr/bin/env python3
"""Double-precision operations per control step, counted from callgrind's
per-instruction counts (--dump-instr=yes) of the step_cost example and the
binary's disassembly, and what they would cost on a Cortex-M4F (no
double-precision FPU: every f64 operation is a library call) and on a
Cortex-M7 (FPv5 double-precision FPU).

    python3 scripts/float-ops.py CALLGRIND_OUT BINARY STEPS

The cycle costs are assumptions, stated in docs/performance.md ("On a
microcontroller"): typical figures of the ARM run-time ABI's soft-float
routines on an M4 and of the M7's FPU. Vector instructions count one
operation per lane; a fused multiply-add counts two.
"""
import re
import subprocess
import sys

out_file, binary, steps = sys.argv[1], sys.argv[2], int(sys.argv[3])

# Executions per instruction address, inside the binary itself.
counts = {}
skip_next = False
in_binary = False
with open(out_file) as f:
    for line in f:
        if line.startswith("ob="):
            in_binary = line.strip().endswith(binary.split("/")[-1])
            continue
        if line.startswith("calls="):
            skip_next = True
            continue
        if not line.startswith("0x"):
            continue
        if skip_next:
            skip_next = False
            continue
        if not in_binary:
            continue
        parts = line.split()
        address, ir = int(parts[0], 16), int(parts[-1])
        counts[address] = counts.get(address, 0) + ir

# Mnemonics by address.
mnemonic = {}
dump = subprocess.run(["objdump", "-d", "--no-show-raw-insn", binary], capture_output=True, text=True, check=True)
for line in dump.stdout.splitlines():
    m = re.match(r"\s*([0-9a-f]+):\s+(\S+)\s*(.*)", line)
    if m:
        mnemonic[int(m.group(1), 16)] = (m.group(2), m.group(3))

classes = {"add": 0, "mul": 0, "div": 0, "sqrt": 0, "compare": 0, "convert": 0}
total_instructions = sum(counts.values())
f64_instructions = 0
for address, n in counts.items():
    name, operands = mnemonic.get(address, ("?", ""))
    lanes = 4 if "%ymm" in operands else 2
    kind, width = None, 1
    if m := re.fullmatch(r"v?(add|sub|mul|div|sqrt|min|max)(sd|pd)", name):
        op = m.group(1)
        kind = {"add": "add", "sub": "add", "min": "compare", "max": "compare", "mul": "mul", "div": "div", "sqrt": "sqrt"}[op]
        width = 1 if m.group(2) == "sd" else lanes
    elif m := re.fullmatch(r"vfn?m(add|sub)(132|213|231)(sd|pd)", name):
        kind, width = "fma", (1 if m.group(3) == "sd" else lanes)
    elif re.fullmatch(r"v?u?comisd|v?cmp\w*sd", name):
        kind = "compare"
    elif re.fullmatch(r"v?cmp\w*pd", name):
        kind, width = "compare", lanes
    elif re.fullmatch(r"v?cvt\w*(sd|2sd|pd|2pd)\w*", name) and "ss" not in name:
        kind = "convert"
    if kind is None:
        continue
    f64_instructions += n
    if kind == "fma":
        classes["mul"] += n * width
        classes["add"] += n * width
    else:
        classes[kind] += n * width

per_step = {k: v / steps for k, v in classes.items()}
other = (total_instructions - f64_instructions) / steps
# Cycles per operation (see the docstring).
m4f = {"add": 80, "mul": 90, "div": 400, "sqrt": 600, "compare": 30, "convert": 40}
m7 = {"add": 1, "mul": 1, "div": 16, "sqrt": 16, "compare": 1, "convert": 1}
cycles_m4f = sum(per_step[k] * m4f[k] for k in m4f) + other
cycles_m7 = sum(per_step[k] * m7[k] for k in m7) + other
print(" ".join(f"{k}={v:.0f}" for k, v in per_step.items()), f"other={other:.0f}",
      f"m4f_cycles={cycles_m4f:.0f} m7_cycles={cycles_m7:.0f}")
