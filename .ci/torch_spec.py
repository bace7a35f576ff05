"""Print the pip requirement for torch: a local CPU wheel when pip can see one, else ``torch``.

The machines this project is built on carry a CPU build of torch in a pip ``find-links``
directory, while ``pip install torch`` from the index pulls a multi-GB CUDA build. This script
looks in every ``find-links`` directory pip is configured with (``pip config``, ``PIP_FIND_LINKS``)
for a torch wheel matching this interpreter and prints ``torch==<version>`` for the newest one.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path


def find_links() -> list[Path]:
    dirs = os.environ.get("PIP_FIND_LINKS", "").split()
    try:
        out = subprocess.run(
            [sys.executable, "-m", "pip", "config", "list"],
            capture_output=True,
            text=True,
            check=False,
        ).stdout
    except OSError:
        out = ""
    for line in out.splitlines():
        key, _, value = line.partition("=")
        if key.strip().endswith("find-links"):
            dirs.extend(value.strip().strip("'\"").split())
    return [Path(d.removeprefix("file://")) for d in dirs if d]


def main() -> None:
    tag = f"cp{sys.version_info.major}{sys.version_info.minor}"
    pattern = re.compile(rf"^torch-(\d+\.\d+\.\d+)\+cpu-{tag}-{tag}-.*\.whl$")
    found = []
    for directory in find_links():
        if directory.is_dir():
            for wheel in directory.iterdir():
                m = pattern.match(wheel.name)
                if m:
                    found.append(tuple(int(x) for x in m.group(1).split(".")))
    if found:
        print("torch==" + ".".join(map(str, max(found))))
    else:
        print("torch")


if __name__ == "__main__":
    main()
