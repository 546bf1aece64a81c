#!/usr/bin/env python3
"""Instructions, loads and stores a step of a `honker run`, in all and per function, from
callgrind's per-instruction counts and the binary's disassembly.

    valgrind --tool=callgrind --dump-instr=yes --callgrind-out-file=OUT \\
        target/release/honker run --scenario P --no-timeseries --out DIR
    python3 scripts/instruction-mix.py OUT target/release/honker --steps 120000

`--steps` is the run's number of steps (`steps` in its summary.json). Only the binary's own
instructions run at least half as often as there are steps are counted (the step's own code:
start-up and output fall below; the C library's, such as `sin`, are left out), each weighted
by how often it ran, over the steps. A load is an instruction that reads memory (a memory
source operand, a compare or test against memory, a `pop`, a `ret`, a read-modify-write, an
indirect jump or call), a store one that writes it (a memory destination, a `push`, a call's
return address); an instruction that does both counts once in each. The most frequent
mnemonics are listed too (`--mnemonics N`), and `--function NAME` lists, instruction by
instruction in address order, the step's code of the functions whose name contains NAME (each
instruction with how often it ran a step, and L / S where it loads or stores). Needs `llvm-objdump` and `llvm-nm` (AT&T syntax)
on the PATH.
"""

import argparse
import bisect
import collections
import os
import re
import signal
import subprocess
import sys


def fail(msg):
    print(f"instruction-mix: {msg}", file=sys.stderr)
    sys.exit(1)


def self_costs(path, binary):
    """Each instruction address's own count (calls' inclusive costs left out), in `binary`
    only (not in the shared libraries it calls)."""
    cost = collections.Counter()
    addr = line = 0
    after_call = False
    objects = {}
    in_binary = False
    columns = 1
    target = os.path.realpath(binary)
    try:
        lines = open(path)
    except OSError as e:
        fail(f"{path}: {e.strerror}")
    with lines:
        header = lines.readline()
        if not header.startswith("# callgrind format"):
            fail(f"{path}: not a callgrind output file")
        for raw in lines:
            l = raw.strip()
            if not l:
                continue
            head = l.split()[0]
            if "=" in head or ":" in head:
                # fn=, fl=, ob=, cfn=, calls=, positions:, events: ...
                if head.startswith("calls="):
                    after_call = True
                if head.startswith(("ob=", "cob=")):
                    # "ob=(n) path" names object n (so may "cob=", the object a call goes
                    # to); "ob=(n)" alone refers to it again
                    m = re.match(r"c?ob=(?:\((\d+)\))?\s*(.*)", l)
                    key, name = m.group(1), m.group(2)
                    if name:
                        objects[key] = name
                    if head.startswith("ob="):
                        in_binary = os.path.realpath(objects.get(key, name)) == target
                if head == "positions:":
                    if "instr" not in l:
                        fail(f"{path}: recorded without --dump-instr=yes")
                    columns = len(l.split()) - 1
                continue
            if l[0] not in "0123456789+-*":
                continue
            parts = l.split()

            def pos(tok, prev):
                if tok == "*":
                    return prev
                if tok[0] in "+-":
                    return prev + int(tok, 0)
                return int(tok, 0)

            addr = pos(parts[0], addr)
            if columns > 1 and len(parts) > 1:
                line = pos(parts[1], line)
            count = int(parts[columns]) if len(parts) > columns else 0
            if after_call:
                after_call = False
                continue
            if in_binary:
                cost[addr] += count
    return cost


def disassemble(binary, lo, hi):
    """{address: (mnemonic, operands)} for [lo, hi)."""
    try:
        out = subprocess.run(
            ["llvm-objdump", "-d", "--no-show-raw-insn",
             f"--start-address={lo:#x}", f"--stop-address={hi:#x}", binary],
            capture_output=True, text=True, check=True).stdout
    except (OSError, subprocess.CalledProcessError) as e:
        fail(f"llvm-objdump on {binary}: {e}")
    ins = {}
    for l in out.splitlines():
        m = re.match(r"\s*([0-9a-f]+):\s+(\S+)\s*(.*)", l)
        if m:
            ins[int(m.group(1), 16)] = (m.group(2), m.group(3).split("#")[0].strip())
    return ins


def functions(binary):
    """Sorted (start address, demangled name) of the binary's code symbols."""
    try:
        out = subprocess.run(["llvm-nm", "-C", "--numeric-sort", binary],
                             capture_output=True, text=True, check=True).stdout
    except (OSError, subprocess.CalledProcessError) as e:
        fail(f"llvm-nm on {binary}: {e}")
    syms = []
    for l in out.splitlines():
        p = l.strip().split(" ", 2)
        if len(p) == 3 and p[0] and p[1] in "tTwW":
            syms.append((int(p[0], 16), p[2]))
    return syms


def readable(name):
    """A symbol as Rust writes it: the hash left off, the legacy mangling's escapes undone."""
    name = re.sub(r"::h[0-9a-f]{16}$", "", name)
    for esc, ch in (("$LT$", "<"), ("$GT$", ">"), ("$u20$", " "), ("$RF$", "&"), ("$C$", ","),
                    ("$u7b$", "{"), ("$u7d$", "}"), ("..", "::")):
        name = name.replace(esc, ch)
    return name[1:] if name.startswith("_<") else name


COMPARES = ("cmp", "test", "ucomi", "vucomi", "comi", "vcomi", "bt")
READ_MODIFY_WRITE = ("add", "sub", "and", "or", "xor", "inc", "dec", "neg", "not", "shl",
                     "shr", "sar")


def loads_stores(mnemonic, operands):
    """(reads memory, writes memory) of one instruction in AT&T syntax (destination last)."""
    if mnemonic.startswith("push"):
        return False, True
    if mnemonic.startswith(("pop", "ret")):
        return True, False
    if mnemonic.startswith("call"):
        # the return address pushed; an indirect call reads its target too
        return "(" in operands, True
    if "(" not in operands or mnemonic.startswith(("lea", "nop", "prefetch")):
        return False, False
    if mnemonic.startswith("j"):
        return True, False  # an indirect jump reads its target
    ops = [o.strip() for o in re.split(r",\s*(?![^()]*\))", operands)]
    if mnemonic.startswith(COMPARES):
        return True, False
    dest_mem = "(" in ops[-1]
    src_mem = any("(" in o for o in ops[:-1])
    if dest_mem and len(ops) > 1 and mnemonic.startswith(READ_MODIFY_WRITE):
        return True, True
    if dest_mem and len(ops) == 1 and mnemonic.startswith(("inc", "dec", "neg", "not")):
        return True, True
    return src_mem, dest_mem


def main():
    # a closed pipe ends the listing quietly, as it does `cat`
    signal.signal(signal.SIGPIPE, signal.SIG_DFL)
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("callgrind_out", help="callgrind's output, recorded with --dump-instr=yes")
    ap.add_argument("binary", help="the honker binary that was run")
    ap.add_argument("--steps", type=int, required=True, help="steps of the run")
    ap.add_argument("--mnemonics", type=int, default=0, help="list the N most frequent")
    ap.add_argument("--function", metavar="NAME",
                    help="list the step's instructions of the functions whose name contains NAME")
    a = ap.parse_args()
    if a.steps < 1:
        fail("--steps must be at least 1")
    cost = self_costs(a.callgrind_out, a.binary)
    hot = {ad: c for ad, c in cost.items() if c >= 0.5 * a.steps}
    if not hot:
        fail(f"{a.callgrind_out}: no instruction ran {a.steps // 2} times or more")
    ins = disassemble(a.binary, min(hot), max(hot) + 16)
    syms = functions(a.binary)
    starts = [s for s, _ in syms]
    per = collections.defaultdict(lambda: [0.0, 0.0, 0.0])
    mnem = collections.Counter()
    listing = []
    unknown = 0.0
    for ad, c in hot.items():
        n = c / a.steps
        if ad not in ins:
            unknown += n
            continue
        op, operands = ins[ad]
        i = bisect.bisect_right(starts, ad) - 1
        name = syms[i][1] if i >= 0 else "?"
        rd, wr = loads_stores(op, operands)
        f = per[name]
        f[0] += n
        f[1] += n * rd
        f[2] += n * wr
        mnem[op] += n
        if a.function and a.function in readable(name):
            listing.append((ad, n, rd, wr, op, operands))
    tot = [sum(f[k] for f in per.values()) for k in range(3)]
    print(f"a step: {tot[0]:.0f} instructions, {tot[1]:.0f} loads, {tot[2]:.0f} stores"
          + (f" ({unknown:.0f} instructions not found in the disassembly)" if unknown >= 1 else ""))
    print()
    print("| function | instructions | loads | stores |")
    print("|---|---|---|---|")
    for name, (n, rd, wr) in sorted(per.items(), key=lambda kv: -kv[1][0]):
        if n >= 1:
            short = readable(name)
            print(f"| `{short[:100]}` | {n:.0f} | {rd:.0f} | {wr:.0f} |")
    if a.mnemonics:
        print()
        print("| mnemonic | a step |")
        print("|---|---|")
        for op, n in mnem.most_common(a.mnemonics):
            print(f"| `{op}` | {n:.1f} |")
    if a.function:
        print()
        if not listing:
            fail(f"no instruction of the step is in a function whose name contains {a.function!r}")
        print(f"functions containing `{a.function}`: {sum(l[1] for l in listing):.1f} "
              "instructions a step")
        for ad, n, rd, wr, op, operands in sorted(listing):
            mem = ("L" if rd else " ") + ("S" if wr else " ")
            print(f"{ad:x} {n:6.2f} {mem} {op} {operands}")


if __name__ == "__main__":
    main()
