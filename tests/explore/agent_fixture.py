#!/usr/bin/python3
"""A tiny external exploration agent for the protocol tests (docs/explore.md).

Modes (argv[1]): rule - forward, left after a bump, right when lost or when
the RGB path names "turn me", done at step 5; exit - exits with status 3
after the first observation; garbage - answers "jump"; sleep - never answers.
"""
import sys
import time
import urllib.parse

mode = sys.argv[1]
greeting = sys.stdin.readline().split()
if greeting[:2] != ["simslam_explore", "1"]:
    print("bad greeting", flush=True)
    sys.exit(1)
for line in sys.stdin:
    fields = line.split()
    if fields[0] != "obs":
        print("unexpected", flush=True)
        continue
    step = int(fields[1])
    lost = fields[4] == "lost"
    rest = fields[5:] if lost else fields[11:]
    bumped, rgb = rest[0] == "1", urllib.parse.unquote(rest[1])
    if mode == "exit":
        print("agent failure: giving up", file=sys.stderr, flush=True)
        sys.exit(3)
    if mode == "garbage":
        print("jump", flush=True)
        continue
    if mode == "sleep":
        time.sleep(30)
    if step >= 5:
        print("done", flush=True)
    elif lost or "turn me" in rgb:
        print("right", flush=True)
    elif bumped:
        print("left", flush=True)
    else:
        print("forward", flush=True)
