"""Runs the firmware (firmware/src/main.rs) in an emulated Cortex-M4F and
counts what each controller step costs.

    python firmware/run.py FIRMWARE.elf REFERENCE_DIR [--json OUT.json]

REFERENCE_DIR holds `inputs.bin` and `expected.bin` from the host
(`cargo run --release -p mecanum-control --example firmware_reference`).
For each of the firmware's six controllers (FXAFC-G, FXAFC-GS, STSMC in f32,
then in f64) every recorded sample is written into the firmware's input,
`mecanum_firmware_step` is called, and the torques it writes are compared
with the host's, bit for bit. A sample in ten (one in a hundred for f64) is
counted: its instructions, and its cycles by the model below.

The emulator is unicorn (QEMU's CPU core): a Cortex-M4 with its FPU, the
firmware's flash and SRAM mapped at the STM32F405's addresses. It executes
the real firmware build instruction by instruction, but it has no timing.
The cycles are counted by a model of the Cortex-M4's documented timings
(ARM Cortex-M4 Technical Reference Manual, "Instruction timings"; FPv4-SP
from the Cortex-M4 FPU timings), on memory without wait states (code in
flash behind the STM32's ART accelerator, data in SRAM):

    1   data processing, moves, multiplies (MUL, MLA, UMULL, ...), IT,
        not-taken branches, FPU add/sub/mul/abs/neg/compare/convert/move
    2   single loads and stores (LDR, STR, VLDR, VSTR, ...), VMOV of two registers
    3   taken branches (1 + a pipeline refill of 2), LDRD/STRD,
        FPU multiply-accumulate (VMLA, VMLS, VFMA, ...)
    1+N LDM/STM/PUSH/POP/VLDM/VSTM/VPUSH/VPOP of N registers (+2 if POP loads PC)
    12  integer division (SDIV, UDIV; the upper bound, 2-12)
    14  VDIV.F32, VSQRT.F32

Exits with status 1 if a torque differs from the host's, or a controller
panics, refuses a sample the host accepted, or misses its target.
"""

import argparse
import json
import struct
import sys

from capstone import CS_ARCH_ARM, CS_MODE_MCLASS, CS_MODE_THUMB, Cs
from elftools.elf.elffile import ELFFile
from unicorn import UC_ARCH_ARM, UC_HOOK_BLOCK, UC_MODE_MCLASS, UC_MODE_THUMB, Uc, UcError
from unicorn.arm_const import UC_ARM_REG_LR, UC_ARM_REG_PC, UC_ARM_REG_R0, UC_ARM_REG_SP

FLASH, FLASH_SIZE = 0x08000000, 0x100000
RAM, RAM_SIZE = 0x20000000, 0x20000
# Calls return here: an address in flash the firmware does not use.
RETURN = FLASH + FLASH_SIZE - 0x100
INPUT_WORDS, OUTPUT_WORDS = 17, 4

CONTROLLERS = [
    # (name, precision, count one sample in, target cycles per step)
    ("FXAFC-G", "f32", 10, 40_000),
    ("FXAFC-GS", "f32", 10, None),
    ("STSMC", "f32", 10, 3_000),
    ("FXAFC-G", "f64", 100, None),
    ("FXAFC-GS", "f64", 100, None),
    ("STSMC", "f64", 100, None),
]


def instruction_cycles(insn):
    """The model's cycles of one instruction, not counting a taken branch's refill."""
    m = insn.mnemonic.split(".")[0]
    ops = insn.op_str
    if m in ("vdiv", "vsqrt"):
        return 14
    if m in ("sdiv", "udiv"):
        return 12
    if m in ("vmla", "vmls", "vnmla", "vnmls", "vfma", "vfms", "vfnma", "vfnms"):
        return 3
    if m in ("ldm", "ldmia", "ldmdb", "stm", "stmia", "stmdb", "push", "pop",
             "vldm", "vldmia", "vldmdb", "vstm", "vstmia", "vstmdb", "vpush", "vpop"):
        registers = ops[ops.index("{") + 1:ops.index("}")] if "{" in ops else ""
        count = 0
        for part in registers.split(","):
            part = part.strip()
            if "-" in part:
                low, high = part.split("-")
                count += int(high.strip()[1:]) - int(low.strip()[1:]) + 1
            elif part:
                count += 1
        extra = 2 if m == "pop" and "pc" in registers else 0
        return 1 + count + extra
    if m in ("ldrd", "strd"):
        return 3
    if m.startswith("ldr") or m.startswith("str") or m in ("vldr", "vstr"):
        return 2
    if m == "vmov" and ops.count(",") >= 2:
        return 2
    return 1


class Firmware:
    """The firmware loaded into a fresh emulated microcontroller."""

    def __init__(self, path):
        with open(path, "rb") as f:
            elf = ELFFile(f)
            self.symbols = {
                s.name: s["st_value"] for s in elf.get_section_by_name(".symtab").iter_symbols()
            }
            self.sections = {s.name: s["sh_size"] for s in elf.iter_sections()}
            segments = [
                (seg["p_vaddr"], seg.data()) for seg in elf.iter_segments()
                if seg["p_type"] == "PT_LOAD" and seg["p_filesz"]
            ]
        self.uc = Uc(UC_ARCH_ARM, UC_MODE_THUMB | UC_MODE_MCLASS)
        self.uc.mem_map(FLASH, FLASH_SIZE)
        self.uc.mem_map(RAM, RAM_SIZE)
        for address, data in segments:
            self.uc.mem_write(address, data)
        self.disassembler = Cs(CS_ARCH_ARM, CS_MODE_THUMB | CS_MODE_MCLASS)
        self.blocks = {}
        self.hook = None
        self.instructions = 0
        self.cycles = 0
        self.last_end = None

    def count(self, on):
        """Counts the next calls' instructions and cycles (a hook on every
        block slows the emulator down a hundredfold: only while counting)."""
        if on and self.hook is None:
            self.hook = self.uc.hook_add(UC_HOOK_BLOCK, self._block)
        elif not on and self.hook is not None:
            self.uc.hook_del(self.hook)
            self.hook = None
        else:
            return
        # Blocks translated before the change would keep the old hooks.
        self.uc.ctl_flush_tb()

    def _block(self, uc, address, size, _user):
        block = self.blocks.get(address)
        if block is None:
            code = bytes(uc.mem_read(address, size))
            insns = list(self.disassembler.disasm(code, address))
            block = (len(insns), sum(instruction_cycles(i) for i in insns), address + size)
            self.blocks[address] = block
        if self.last_end is not None and address != self.last_end:
            self.cycles += 2  # the last block ended in a taken branch: its refill
        count, cycles, end = block
        self.instructions += count
        self.cycles += cycles
        self.last_end = end

    def call(self, name, argument=0):
        uc = self.uc
        uc.reg_write(UC_ARM_REG_SP, RAM + RAM_SIZE - 16)
        uc.reg_write(UC_ARM_REG_LR, RETURN | 1)
        uc.reg_write(UC_ARM_REG_R0, argument)
        self.last_end = None
        try:
            uc.emu_start(self.symbols[name] | 1, RETURN)
        except UcError as error:
            pc = uc.reg_read(UC_ARM_REG_PC)
            raise RuntimeError(f"{name} stopped at {pc:#x}: {error} (a panic ends on `udf`)")
        return struct.unpack("<i", struct.pack("<I", uc.reg_read(UC_ARM_REG_R0)))[0]

    def write_input(self, words):
        self.uc.mem_write(self.symbols["MECANUM_FIRMWARE_INPUT"], struct.pack("<17d", *words))

    def read_output(self):
        data = self.uc.mem_read(self.symbols["MECANUM_FIRMWARE_OUTPUT"], 8 * OUTPUT_WORDS)
        return struct.unpack("<4d", bytes(data))


def read_words(path, per_record):
    with open(path, "rb") as f:
        data = f.read()
    n = len(data) // 8
    words = struct.unpack(f"<{n}d", data)
    return [words[i:i + per_record] for i in range(0, n, per_record)]


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("elf")
    parser.add_argument("reference")
    parser.add_argument("--json")
    args = parser.parse_args()
    inputs = read_words(f"{args.reference}/inputs.bin", INPUT_WORDS)
    expected = read_words(f"{args.reference}/expected.bin", OUTPUT_WORDS)
    samples = len(inputs)
    if len(expected) != len(CONTROLLERS) * samples:
        sys.exit(f"expected.bin holds {len(expected)} records, not {len(CONTROLLERS)} x {samples}")
    firmware = Firmware(args.elf)
    failures, rows = [], []
    for which, (name, precision, every, target) in enumerate(CONTROLLERS):
        if firmware.call("mecanum_firmware_start", which) != 0:
            failures.append(f"{name} {precision}: this firmware build does not have it")
            continue
        counts, differing = [], 0
        for k, words in enumerate(inputs):
            firmware.write_input(words)
            counted = k % every == every - 1
            firmware.count(counted)
            firmware.instructions = firmware.cycles = 0
            status = firmware.call("mecanum_firmware_step")
            want = expected[which * samples + k]
            if status != 0:
                if all(w == w for w in want):
                    failures.append(f"{name} {precision}: refused sample {k} (status {status}), the host did not")
                    break
                continue
            got = firmware.read_output()
            if [struct.pack("<d", v) for v in got] != [struct.pack("<d", v) for v in want]:
                differing += 1
                if differing == 1:
                    failures.append(f"{name} {precision}: sample {k}: torques {got} against the host's {want}")
            if counted:
                counts.append((firmware.instructions, firmware.cycles))
        firmware.count(False)
        if not counts:
            continue
        instructions = [c[0] for c in counts]
        cycles = [c[1] for c in counts]
        row = {
            "controller": name,
            "precision": precision,
            "samples": samples,
            "differing_torques": differing,
            "counted_steps": len(counts),
            "instructions_mean": sum(instructions) / len(instructions),
            "instructions_max": max(instructions),
            "cycles_mean": sum(cycles) / len(cycles),
            "cycles_max": max(cycles),
            "target_cycles": target,
        }
        rows.append(row)
        if target is not None and row["cycles_max"] > target:
            failures.append(f"{name} {precision}: {row['cycles_max']} cycles at most, the target is {target}")
    print(f"{samples} samples per controller; torques compared with the host's bit for bit")
    print("| controller | precision | instructions per step (mean, max) | cycles per step (mean, max) "
          "| at 168 MHz, 1 kHz | target |")
    print("|---|---|---|---|---|---|")
    for r in rows:
        load = 100 * r["cycles_max"] * 1000 / 168e6
        target = f"{r['target_cycles']:,}" if r["target_cycles"] else "-"
        print(f"| {r['controller']} | {r['precision']} | {r['instructions_mean']:,.0f}, {r['instructions_max']:,} "
              f"| {r['cycles_mean']:,.0f}, {r['cycles_max']:,} | {load:.1f} % | {target} |")
    size = {k: firmware.sections.get(k, 0) for k in (".text", ".rodata", ".data", ".bss")}
    print("firmware sections (bytes):", ", ".join(f"{k} {v:,}" for k, v in size.items()))
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"samples": samples, "steps": rows, "sections": size}, f, indent=2)
    for failure in failures:
        print("FAILED:", failure, file=sys.stderr)
    sys.exit(1 if failures else 0)


if __name__ == "__main__":
    main()
