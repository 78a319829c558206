"""Re-run the commands of docs/tutorial.md and write their outputs into it.

    source env.sh && python scripts/update_tutorial.py

Each ```text block that starts with "$ " holds commands and what they
printed; the commands run in order in a scratch folder holding the bundled runs
and the tutorial's effect files (each ```python block after "Save this as
`NAME.py`:"), and each block's
outputs are replaced by the new ones. Prose numbers around the blocks are
not touched: read the diff and update them.
"""

import re
import shlex
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TUTORIAL = ROOT / 'docs' / 'tutorial.md'
DATA = ROOT / 'ros2_ws' / 'src' / 'mmir_sim' / 'data'
BLOCK = re.compile(r'```text\n(\$ .*?)```', flags=re.DOTALL)
SAVED = re.compile(r'Save this as `([\w.]+)`:\n\n```python\n(.*?)```', flags=re.DOTALL)


def run_block(block: str, folder: Path) -> str:
    """The block with each "$ command" line followed by what the command prints now."""
    lines = []
    for command in re.findall(r'^\$ (.*)$', block, flags=re.MULTILINE):
        done = subprocess.run(
            shlex.split(command), cwd=folder, capture_output=True, text=True, timeout=600
        )
        if done.returncode != 0:
            sys.exit(f'update_tutorial: "{command}" failed: {done.stderr.strip()}')
        lines.append(f'$ {command}\n{done.stderr}{done.stdout}')
    return ''.join(lines)


def main() -> int:
    """Rewrite the tutorial's command outputs."""
    text = TUTORIAL.read_text(encoding='utf-8')
    with tempfile.TemporaryDirectory() as scratch:
        folder = Path(scratch)
        for run in sorted(DATA.glob('*.csv')):
            shutil.copy(run, folder / run.name)
        for name, code in SAVED.findall(text):
            (folder / name).write_text(code, encoding='utf-8')
        text = BLOCK.sub(lambda m: '```text\n' + run_block(m.group(1), folder) + '```', text)
    TUTORIAL.write_text(text, encoding='utf-8')
    print(f'update_tutorial: {TUTORIAL.relative_to(ROOT)} rewritten; check the prose numbers')
    return 0


if __name__ == '__main__':
    sys.exit(main())
