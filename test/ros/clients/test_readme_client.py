"""The README's rclpy client, run as it is printed, against the real node over DDS."""
import re
import subprocess
import sys
from pathlib import Path

README = Path(__file__).resolve().parents[3] / 'README.md'


def test_the_readme_client_picks_from_the_table(default_node, tmp_path):
    blocks = re.findall(r'^```python\n(.*?)^```', README.read_text(), re.M | re.S)
    assert len(blocks) == 1
    script = tmp_path / 'client.py'
    script.write_text(blocks[0])
    done = subprocess.run([sys.executable, str(script)], capture_output=True, text=True,
                          timeout=300)
    assert done.returncode == 0, done.stderr
    lines = done.stdout.strip().splitlines()
    assert len(lines) == 3, done.stdout  # max_count=3: three grasps, best first
    ranks = [int(line.split()[0]) for line in lines]
    assert ranks == sorted(ranks)
    assert all('geometry_msgs.msg.Point(' in line for line in lines)
    assert default_node.proc.poll() is None
