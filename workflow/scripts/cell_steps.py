"""What every cell script of the workflows shares: running one tool as a step of a cell (its log, wall time, peak
memory, and on failure the tool's last line in the cell) and writing the cell's JSON atomically."""
import json, os, re, subprocess, sys, time


def step(cell, stem, name, cmd):
    """Runs a tool (its output in <stem>_<name>.log); returns (ok, wall s, peak MiB). A failure is recorded in
    cell["failed"] as "<name>: <the tool's last line>"."""
    log = f"{stem}_{name}.log"
    t0 = time.time()
    with open(log, "w") as f:
        r = subprocess.run(["/usr/bin/time", "-f", "PEAK_KIB %M"] + cmd, stdout=f, stderr=subprocess.STDOUT)
    wall = time.time() - t0
    text = open(log, errors="replace").read()
    peak = re.findall(r"PEAK_KIB (\d+)", text)
    if r.returncode != 0:
        lines = [l for l in text.splitlines() if l.strip() and not l.startswith(("PEAK_KIB", "Command exited"))
                 and "WARNING ** io" not in l]
        cell["failed"] = f"{name}: " + (lines[-1] if lines else f"exit {r.returncode}")
    return r.returncode == 0, wall, int(peak[-1]) / 1024 if peak else float("nan")


def finish(cell, out):
    """Writes the cell's JSON (to a temporary name, then renamed) and exits 0: a failed cell is a result too."""
    with open(out + ".partial", "w") as f:
        json.dump(cell, f, indent=1)
    os.replace(out + ".partial", out)
    sys.exit(0)
