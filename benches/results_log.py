"""What the study scripts under benches/ share: running the release binary for JSON, and a
resumable results file (one JSON line per finished run, keyed, so a rerun skips them)."""
import json
import os
import subprocess

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BIN = os.environ.get("ASDPLAN_BIN", os.path.join(ROOT, "target", "release", "asdplan"))


def run(args):
    """`asdplan ARGS` (the command prints JSON), parsed."""
    out = subprocess.run([BIN] + args, capture_output=True, text=True, check=True)
    return json.loads(out.stdout)


class Log:
    """The results in `path`: `record(key, fn)` returns the stored result for `key`, or
    runs `fn()` and appends what it returns."""

    def __init__(self, path):
        self.done = {}
        if os.path.exists(path):
            for line in open(path):
                r = json.loads(line)
                self.done[r["key"]] = r
        self.file = open(path, "a")

    def record(self, key, fn):
        if key not in self.done:
            self.done[key] = dict(key=key, **fn())
            self.file.write(json.dumps(self.done[key]) + "\n")
            self.file.flush()
        return self.done[key]
