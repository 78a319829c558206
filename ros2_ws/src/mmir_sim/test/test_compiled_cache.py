"""The kernel's numba cache is dropped when any of its source files changes."""

from mmir_sim.model.compiled import STAMP, drop_stale_cache


def test_cache_is_dropped_only_when_a_source_changes(tmp_path):
    (tmp_path / 'kernel.py').write_text('x = 1\n')
    (tmp_path / 'layout.py').write_text('N = 4\n')
    cache = tmp_path / '__pycache__'
    cache.mkdir()
    old = cache / 'kernel.integrate-1.py311.nbi'
    old.write_text('stale')
    sources = ('kernel.py', 'layout.py')
    assert drop_stale_cache(tmp_path, sources)  # no stamp yet: unknown sources
    assert not old.exists() and (cache / STAMP).exists()
    fresh = cache / 'kernel.integrate-1.py311.nbc'
    fresh.write_text('compiled from these sources')
    assert not drop_stale_cache(tmp_path, sources)  # nothing changed: cache kept
    assert fresh.exists()
    (tmp_path / 'layout.py').write_text('N = 5\n')  # a file numba does not track
    assert drop_stale_cache(tmp_path, sources)
    assert not fresh.exists()


def test_an_unwritable_cache_folder_is_left_alone(tmp_path):
    (tmp_path / 'kernel.py').write_text('x = 1\n')
    (tmp_path / '__pycache__').write_text('not a folder')
    assert not drop_stale_cache(tmp_path, ('kernel.py',))
