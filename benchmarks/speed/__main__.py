"""``python -m benchmarks.speed``: same as ``lfd-bench speed``."""

from benchmarks.cli import main

if __name__ == "__main__":
    raise SystemExit(main(["speed", *__import__("sys").argv[1:]]))
