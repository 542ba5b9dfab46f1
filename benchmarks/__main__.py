"""``python -m benchmarks``: see :mod:`benchmarks.harness`."""

from .harness import main

if __name__ == "__main__":
    main()
