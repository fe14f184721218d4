#!/usr/bin/python3
"""benchmarks/timeline.py [--interval S] [--bin S] [--cores N] -- COMMAND...

Where a run's cores sit idle: runs COMMAND (meant for `meshsal MESH OUT -v`; any program whose
stderr lines end its steps will do), polls /proc every S seconds (default 0.05) for the CPU
seconds of the whole process (all its threads, user + system) and its resident memory, and
stamps each line the program writes to stderr. Prints, on stdout:

1. each window between two consecutive step lines (progress lines, "N%" and "done", are not
   steps): when it ends, its wall seconds, the cores it kept busy on average, the core-seconds
   it left idle ((cores - busy) x wall) and the peak resident MiB in it; the first window runs
   from the start, the last ends when the process does;
2. the whole run: wall seconds, CPU seconds, idle core-seconds, peak MiB;
3. the cores busy per bin of --bin seconds (default 0.5): one "t:busy" pair each.

Python: the Debian interpreter (/usr/bin/python3), standard library only. Linux only (/proc).
The figures are the process's own: on a shared machine another process's load shows as idle
here. The program's stderr is not passed on; its exit code is printed and returned.
"""
import argparse
import bisect
import os
import re
import subprocess
import sys
import threading
import time

PROGRESS = re.compile(r"(\d+%|done)$")


def cpu_and_rss(pid, tick, page):
    """(CPU seconds, resident MiB) of process pid, or None once it is gone."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            fields = f.read().rsplit(")", 1)[1].split()
        with open(f"/proc/{pid}/statm") as f:
            rss = int(f.read().split()[1]) * page / 2**20
    except (OSError, IndexError, ValueError):
        return None
    return (int(fields[11]) + int(fields[12])) / tick, rss


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[1],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--interval", type=float, default=0.05, help="polling period, seconds")
    ap.add_argument("--bin", type=float, default=0.5, help="width of the busy-cores bins, seconds")
    ap.add_argument("--cores", type=int, default=len(os.sched_getaffinity(0)),
                    help="cores the run may use (default: this process's affinity)")
    ap.add_argument("command", nargs=argparse.REMAINDER, help="-- then the command")
    a = ap.parse_args()
    cmd = a.command[1:] if a.command[:1] == ["--"] else a.command
    if not cmd:
        ap.error("give the command after --")
    if a.interval <= 0 or a.bin <= 0 or a.cores < 1:
        ap.error("--interval and --bin must be > 0, --cores >= 1")
    tick, page = os.sysconf("SC_CLK_TCK"), os.sysconf("SC_PAGE_SIZE")

    t0 = time.monotonic()
    try:
        p = subprocess.Popen(cmd, stderr=subprocess.PIPE, stdout=subprocess.DEVNULL, text=True,
                             errors="replace")
    except OSError as e:
        print(f"timeline.py: cannot run {cmd[0]}: {e.strerror}", file=sys.stderr)
        return 127
    lines = []  # (seconds since start, line)

    def read_stderr():
        for line in p.stderr:
            lines.append((time.monotonic() - t0, line.rstrip("\n")))

    reader = threading.Thread(target=read_stderr)
    reader.start()
    samples = [(0.0, 0.0, 0.0)]  # (seconds, CPU seconds, MiB)
    while p.poll() is None:
        s = cpu_and_rss(p.pid, tick, page)
        if s is not None:
            samples.append((time.monotonic() - t0, s[0], s[1]))
        time.sleep(a.interval)
    end = time.monotonic() - t0
    reader.join()
    code = p.wait()

    times = [s[0] for s in samples]

    def cpu_at(t):
        """CPU seconds at t: linear between samples; the last sample holds to the end."""
        i = bisect.bisect_left(times, t)
        if i >= len(samples):
            return samples[-1][1]
        if i == 0 or times[i] == t:
            return samples[i][1]
        (t0_, c0), (t1_, c1) = samples[i - 1][:2], samples[i][:2]
        return c0 + (c1 - c0) * (t - t0_) / (t1_ - t0_)

    def busy(t_from, t_to):
        """Mean cores busy over [t_from, t_to] and the peak MiB, from the samples."""
        wall = t_to - t_from
        inside = samples[bisect.bisect_left(times, t_from):bisect.bisect_right(times, t_to)]
        peak = max([s[2] for s in inside] or [0.0])
        return ((cpu_at(t_to) - cpu_at(t_from)) / wall if wall > 0 else 0.0), peak

    steps = [(t, l) for t, l in lines if not PROGRESS.search(l)]
    print(f"# {' '.join(cmd)}")
    print(f"# {a.cores} cores, polled every {a.interval} s; exit code {code}\n")
    print("| ends at s | wall s | cores busy | idle core-s | peak MiB | step line |")
    print("|---|---|---|---|---|---|")
    start = 0.0
    for t, l in steps + [(end, "(the process ends)")]:
        b, peak = busy(start, t)
        print(f"| {t:.2f} | {t - start:.2f} | {b:.2f} | {max(0.0, (a.cores - b) * (t - start)):.2f} "
              f"| {peak:.0f} | {l.replace('|', '/')[:100]} |")
        start = t
    total_cpu = samples[-1][1]
    peak = max(s[2] for s in samples)
    print(f"\nwhole run: {end:.2f} s wall, {total_cpu:.2f} CPU s, "
          f"{max(0.0, a.cores * end - total_cpu):.2f} idle core-s, peak {peak:.0f} MiB")
    bins = []
    t = 0.0
    while t < end:
        b, _ = busy(t, min(end, t + a.bin))
        bins.append(f"{t:.1f}:{b:.1f}")
        t += a.bin
    print("cores busy per bin:", " ".join(bins))
    return code


if __name__ == "__main__":
    sys.exit(main())
