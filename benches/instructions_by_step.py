#!/usr/bin/env python3
"""Charges each instruction a render ran to the step of the tracer it belongs to.

The pixel loop is one function with the whole tracer inlined into it, so a
profile by function says only "the pixel loop". This script reads a
callgrind profile recorded with per-instruction costs, asks `addr2line` for
each executed address's inline chain (which needs a build with line
tables), and adds the instructions up by the frames of that chain.

    CARGO_PROFILE_RELEASE_DEBUG=line-tables-only cargo build --release --target-dir /tmp/profiled
    valgrind --tool=callgrind --dump-instr=yes --callgrind-out-file=/tmp/render.callgrind \\
        /tmp/profiled/release/rtx render SCENE -o /tmp/out.exr --threads 1 --width 160 --height 120
    python3 benches/instructions_by_step.py /tmp/render.callgrind /tmp/profiled/release/rtx \\
        --per 307200 --under trace_camera_ray_with_first_hit --depth 2

`--per N` divides the counts (by the run's samples, 160 x 120 x 16 above,
to read instructions per sample). `--under NAME` charges each instruction
to the `--depth` frames below the innermost frame whose function name ends
in NAME (instructions outside such a frame are left out); without it the
chain is read from the outermost frame. `--lines` charges each instruction
to the innermost line of the project's own source instead. Used for the
twenty-first round's table in docs/performance.md.
"""

import argparse
import collections
import re
import subprocess
import sys


def self_costs(profile_path):
    """The instructions executed at each address (exclusive of callees)."""
    positions = ["line"]
    costs = collections.Counter()
    last = []
    cost_of_a_call_follows = False

    def position(token, index):
        # callgrind compresses positions: `*` repeats, `+n`/`-n` are relative.
        if token == "*":
            return last[index]
        if token[0] in "+-":
            return last[index] + int(token, 0)
        return int(token, 0)

    with open(profile_path) as profile:
        for line in profile:
            if line.startswith("positions:"):
                positions = line.split()[1:]
                last = [0] * len(positions)
                continue
            if line.startswith("calls="):
                cost_of_a_call_follows = True
                continue
            if not line or not (line[0].isdigit() or line[0] in "+-*"):
                continue
            fields = line.split()
            if not last:
                last = [0] * len(positions)
            values = [position(fields[i], i) for i in range(len(positions))]
            last = values
            if cost_of_a_call_follows:
                # The inclusive cost of a call, charged to its callee's own lines.
                cost_of_a_call_follows = False
                continue
            if len(fields) > len(positions):
                costs[values[0]] += int(fields[len(positions)])
    if positions[0] != "instr":
        sys.exit("the profile has no per-instruction costs: record it with --dump-instr=yes")
    return costs


def inline_chains(binary, addresses):
    """Per address, its frames (function, file:line) from innermost out."""
    result = subprocess.run(
        ["addr2line", "--addresses", "--inlines", "--functions", "--demangle", "-e", binary],
        input="".join(f"0x{address:x}\n" for address in addresses),
        capture_output=True,
        text=True,
        check=True,
    )
    chains = {}
    current = None
    lines = result.stdout.splitlines()
    index = 0
    while index < len(lines):
        if lines[index].startswith("0x"):
            current = int(lines[index], 16)
            chains[current] = []
            index += 1
            continue
        function, location = lines[index], lines[index + 1]
        index += 2
        if function != "??":
            chains[current].append((function, location))
    return chains


def short_name(function):
    """`Type::method` of a demangled path, without generic arguments."""
    while True:
        without = re.sub(r"<[^<>]*>", "", function)
        if without == function:
            break
        function = without
    return "::".join(function.split("::")[-2:])


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("profile")
    parser.add_argument("binary")
    parser.add_argument("--per", type=float, default=1.0, help="divide the counts by this")
    parser.add_argument("--under", help="charge to the frames below this function")
    parser.add_argument("--depth", type=int, default=2, help="frames to name each step by")
    parser.add_argument("--lines", action="store_true", help="charge to the project's source lines")
    parser.add_argument("--top", type=int, default=40, help="rows to print")
    arguments = parser.parse_args()

    costs = self_costs(arguments.profile)
    chains = inline_chains(arguments.binary, list(costs))
    total = sum(costs.values())
    steps = collections.Counter()
    for address, count in costs.items():
        frames = chains.get(address, [])
        if not frames:
            # Another library (libm, libc): no inline chain to read.
            if not arguments.under:
                steps["(no line information: another library)"] += count
            continue
        if arguments.lines:
            own = [location for _, location in frames if "/src/" in location and "/.cargo/" not in location and "/rustc/" not in location]
            steps[own[0].split("/src/")[-1] if own else "(library) " + short_name(frames[-1][0])] += count
            continue
        names = [short_name(function) for function, _ in reversed(frames)]
        if arguments.under:
            below = [i for i, name in enumerate(names) if name.endswith(arguments.under)]
            if not below:
                continue
            first = below[-1] + 1
            steps[" > ".join(names[first : first + arguments.depth]) or "(itself)"] += count
        else:
            steps[" > ".join(names[: arguments.depth])] += count
    print(f"{total / arguments.per:.1f} instructions in all (per {arguments.per:g})")
    for step, count in steps.most_common(arguments.top):
        print(f"{count / arguments.per:9.1f} {100.0 * count / total:5.1f}%  {step}")


if __name__ == "__main__":
    main()
