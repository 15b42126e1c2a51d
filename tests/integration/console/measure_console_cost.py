#!/usr/bin/env python3
"""The console's CPU over DDS in a live launch (not a test: a measurement, components/console/README.md).

  measure_console_cost.py BUILD_BIN_DIR LAUNCH_FILE [SECONDS] [stream|poll]

BUILD_BIN_DIR/nsteer starts the components it finds beside its own resolved path (/proc/self/exe):
to compare two console builds, give each a folder with real copies of every executable, not
symlinks into a build folder (those run the build folder's binaries).

Starts `nsteer launch LAUNCH_FILE` (a copy of sim_gelatin.yaml with its own domain and a fixed
console port), waits 14 s for the system to run, then reads the console process's utime + stime
(/proc/PID/stat) over SECONDS (default 10) twice: with no client, and while a client streams
like the page does (the state pushed on GET /api/stream, GET /api/image?seq=N once per new frame;
`poll`: GET /api/state every 50 ms instead, as the page did before /api/stream). Also prints the
console's wake-ups per second (voluntary context switches of all its threads): on this VM a
wake-up, not computation, is what most of the console's CPU time goes to. Also
reports the health_monitor process ('monitor') over the first window: the cost of a DDS
participant that only reads heartbeats and events. Stops the launch at the end.
"""
import json
import os
import re
import signal
import subprocess
import sys
import threading
import time
import urllib.request

HZ = os.sysconf("SC_CLK_TCK")


def ticks(pid):
    text = open("/proc/%d/stat" % pid).read()
    f = text[text.rindex(")") + 2:].split()
    return int(f[11]) + int(f[12])


def wakeups(pid):
    """Voluntary context switches of every thread of pid (each one a sleep and a wake-up)."""
    n = 0
    for t in os.listdir("/proc/%d/task" % pid):
        try:
            status = open("/proc/%d/task/%s/status" % (pid, t)).read()
        except OSError:
            continue  # the thread ended
        n += int(status.split("\nvoluntary_ctxt_switches:")[1].split()[0])
    return n


def cpu_percent(pids, seconds):
    a = {p: ticks(p) for p in pids}
    w = {p: wakeups(p) for p in pids}
    t0 = time.time()
    time.sleep(seconds)
    el = time.time() - t0
    return {p: (100.0 * (ticks(p) - a[p]) / HZ / el, (wakeups(p) - w[p]) / el) for p in pids}, el


def poll(base, seconds, out):
    """GET /api/state every 50 ms (the page before /api/stream) and each new frame."""
    t0 = time.time()
    states = frames = 0
    last = -1
    while time.time() - t0 < seconds:
        t = time.time()
        s = json.loads(urllib.request.urlopen(base + "api/state?client=cost", timeout=2).read())
        states += 1
        if s.get("image") and s["image"]["seq"] != last:
            last = s["image"]["seq"]
            urllib.request.urlopen(base + "api/image?seq=%d" % last, timeout=2).read()
            frames += 1
        time.sleep(max(0.0, 0.05 - (time.time() - t)))
    el = time.time() - t0
    out.update(states_per_s=states / el, frames_per_s=frames / el)


def stream(base, seconds, out):
    """What the page does: the state pushed on /api/stream (Server-Sent Events) and each new frame."""
    t0 = time.time()
    states = frames = 0
    last = -1
    with urllib.request.urlopen(base + "api/stream?client=cost", timeout=5) as r:
        for line in r:
            if time.time() - t0 >= seconds:
                break
            if not line.startswith(b"data: "):
                continue
            s = json.loads(line[6:])
            states += 1
            if s.get("image") and s["image"]["seq"] != last:
                last = s["image"]["seq"]
                urllib.request.urlopen(base + "api/image?seq=%d" % last, timeout=2).read()
                frames += 1
    el = time.time() - t0
    out.update(states_per_s=states / el, frames_per_s=frames / el)


def main():
    bin_dir, launch_file = sys.argv[1], sys.argv[2]
    seconds = float(sys.argv[3]) if len(sys.argv) > 3 else 10.0
    client_fn = poll if len(sys.argv) > 4 and sys.argv[4] == "poll" else stream
    env = dict(os.environ, NSTEER_BIN_DIR=bin_dir)
    launch = subprocess.Popen([os.path.join(bin_dir, "nsteer"), "launch", launch_file, "--grace", "3"],
                              stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env)
    lines = []
    threading.Thread(target=lambda: lines.extend(launch.stdout), daemon=True).start()
    try:
        time.sleep(14.0)
        text = "".join(lines)
        pid = {m.group(1): int(m.group(2)) for m in re.finditer(r"started '(\w+)' \(pid (\d+)\)", text)}
        url = re.search(r"console on (http://[0-9.]+:\d+/)", text)
        if "console" not in pid or not url:
            sys.exit("no console in the launch output:\n" + text)
        idle, el = cpu_percent([pid["console"], pid["monitor"]], seconds)
        print("load %s" % open("/proc/loadavg").read().split()[0])
        print("console, no client:        %.2f %% of one core over %.1f s, %.0f wake-ups/s" %
              (idle[pid["console"]][0], el, idle[pid["console"]][1]))
        print("health_monitor (baseline): %.2f %%, %.0f wake-ups/s" % idle[pid["monitor"]])
        got = {}
        client = threading.Thread(target=client_fn, args=(url.group(1), seconds + 2.0, got))
        client.start()
        time.sleep(1.0)
        busy, el = cpu_percent([pid["console"]], seconds)
        client.join()
        print("console, client streaming: %.2f %% of one core over %.1f s, %.0f wake-ups/s "
              "(client: %.1f states/s, %.1f frames/s)" %
              (busy[pid["console"]][0], el, busy[pid["console"]][1], got["states_per_s"], got["frames_per_s"]))
    finally:
        launch.send_signal(signal.SIGINT)
        launch.wait(timeout=20)


if __name__ == "__main__":
    main()
