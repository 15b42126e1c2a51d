#!/usr/bin/env python3
"""Summary of a chromium trace written by console_sim_check.cjs (NSTEER_CONSOLE_TRACE=FILE):
every top-level task of at least MIN_MS on each thread, with its wall time and the thread's CPU
time in it, from the navigation start on. A task whose wall time is many times its CPU time
waited for a core (or for a lock or a page fault), not for its own work.

Usage: trace_summary.py TRACE.json [MIN_MS] [UNTIL_MS]
"""
import collections
import json
import sys


def main():
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    min_ms = float(sys.argv[2]) if len(sys.argv) > 2 else 30.0
    until_ms = float(sys.argv[3]) if len(sys.argv) > 3 else float('inf')
    with open(sys.argv[1]) as f:
        data = json.load(f)
    events = data['traceEvents'] if isinstance(data, dict) else data
    process, thread = {}, {}
    for e in events:
        if e.get('ph') == 'M' and e.get('name') == 'process_name':
            process[e['pid']] = e['args']['name']
        if e.get('ph') == 'M' and e.get('name') == 'thread_name':
            thread[(e['pid'], e['tid'])] = e['args']['name']
    starts = [e['ts'] for e in events if e.get('name') == 'navigationStart' and 'ts' in e]
    if not starts:
        sys.exit('no navigationStart in ' + sys.argv[1])
    t0 = min(starts)
    tasks = collections.defaultdict(list)
    for e in events:
        if e.get('ph') != 'X' or e.get('name') != 'ThreadControllerImpl::RunTask':
            continue
        at_ms = (e['ts'] - t0) / 1000
        if e.get('dur', 0) / 1000 >= min_ms and -1000 <= at_ms <= until_ms:
            tasks[(e['pid'], e['tid'])].append(e)
    for key, list_ in tasks.items():  # the outermost task only (RunTask nests in RunTask)
        list_.sort(key=lambda e: (e['ts'], -e['dur']))
        outer, end = [], -1
        for e in list_:
            if e['ts'] >= end:
                outer.append(e)
                end = e['ts'] + e['dur']
        tasks[key] = outer
    for key, list_ in sorted(tasks.items(), key=lambda kv: -sum(e['dur'] for e in kv[1])):
        wall = sum(e['dur'] for e in list_) / 1000
        cpu = sum(e.get('tdur', 0) for e in list_) / 1000
        print('%s / %s: %d tasks >= %.0f ms, wall %.0f ms, CPU %.0f ms' %
              (process.get(key[0], key[0]), thread.get(key, key[1]), len(list_), min_ms, wall, cpu))
        for e in list_:
            args = e.get('args', {})
            where = args.get('src_func') or args.get('src_file') or ''
            print('  at %7.0f ms  wall %6.1f ms  CPU %6.1f ms  %s' %
                  ((e['ts'] - t0) / 1000, e['dur'] / 1000, e.get('tdur', 0) / 1000, where))


if __name__ == '__main__':
    main()
