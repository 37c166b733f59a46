"""Checkpoints: a damaged one is refused in one line and the previous good one
resumed from; bit flips anywhere in the file are caught or harmless; a partial
write left by a kill is removed; ``--resume`` compares the scene's content."""

import numpy as np
import pytest

from taichi_fluids import checkpoint, cli

SCENE = """# a column of water
size = [0.01, 0.01]
gravity = [0.0, -9.81]
boundary = {{ y = "wall" }}
[[fluids]]
name = "water"
density = 1000.0
viscosity = 1e-4
[run]
duration = {duration}
lbm = {{ resolution = 16 }}
"""


def _run(tmp_path, capsys, duration, *extra, text=None):
    path = tmp_path / "scene.toml"
    path.write_text(text or SCENE.format(duration=duration))
    out = tmp_path / "out"
    code = cli.main(["run", str(path), "--out", str(out), "--every", "5", *extra])
    return code, capsys.readouterr().out, out / "checkpoint.npz"


def test_a_damaged_checkpoint_gives_way_to_the_previous_one(tmp_path, capsys, arch):
    code, _, saved = _run(tmp_path, capsys, 0.001, "--checkpoint-every", "5", "--arch", arch)
    assert code == 0 and checkpoint.previous(saved).exists()
    before, _ = checkpoint.load(checkpoint.previous(saved))
    saved.write_bytes(saved.read_bytes()[:-100])
    code, text, _ = _run(tmp_path, capsys, 0.002, "--resume", "--arch", arch)
    assert code == 0
    assert f"{saved} is damaged (BadZipFile" in text and "resuming from the previous checkpoint" in text
    assert f"at step {before['steps_done']}," in text
    for path in (saved, checkpoint.previous(saved)):
        path.write_bytes(b"PK\x03\x04 not a zip")
    with pytest.raises(SystemExit) as e:
        _run(tmp_path, capsys, 0.003, "--resume", "--arch", arch)
    message = str(e.value.code)
    assert "\n" not in message and message.startswith("taichi-fluids run: --resume: ")
    assert "is damaged" in message and "so is the previous one" in message


def test_bit_flips_are_caught_or_change_nothing(tmp_path, capsys, arch):
    """A flipped bit at 97 places through the file (96 refused when written): the
    load is refused, or every array it returns is the one written (zip's CRC
    guards the arrays)."""
    _, _, saved = _run(tmp_path, capsys, 0.0005, "--arch", arch)
    good, meta = checkpoint.load(saved)
    data = saved.read_bytes()
    refused = 0
    for at in np.linspace(0, len(data) - 1, 97).astype(int):
        flipped = bytearray(data)
        flipped[at] ^= 0x10
        saved.write_bytes(bytes(flipped))
        try:
            state, was = checkpoint.load(saved)
        except checkpoint.DamagedCheckpoint:
            refused += 1
            continue
        assert was == meta and state.keys() == good.keys()
        assert all(np.array_equal(state[k], good[k]) for k in good), at
    assert refused >= 90, refused


def test_a_partial_write_is_removed_and_comments_do_not_make_another_scene(tmp_path, capsys, arch):
    _, _, saved = _run(tmp_path, capsys, 0.0005, "--arch", arch)
    stale = saved.with_name(saved.name + ".tmp")
    stale.write_bytes(b"PK\x03\x04 cut short by a kill")
    edited = SCENE.format(duration=0.0005).replace("# a column of water", "# edited") + "# more\n"
    edited = edited.replace("density = 1000.0\nviscosity = 1e-4", "viscosity = 1e-4\ndensity = 1e3")
    code, text, _ = _run(
        tmp_path, capsys, 0.0005, "--resume", "--duration", "0.001", "--arch", arch, text=edited
    )
    assert code == 0 and f"removed {stale}" in text and not stale.exists()
    assert "resumed from" in text and "; mass kept to 10⁻⁶;" in text
    other = edited.replace("density = 1e3", "density = 999.0")
    with pytest.raises(SystemExit) as e:
        _run(tmp_path, capsys, 0.0005, "--resume", "--duration", "0.002", "--arch", arch, text=other)
    assert "was written for another scene, method or options" in str(e.value.code)
