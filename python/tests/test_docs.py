"""The package's documented examples run as written."""

import doctest

import vfrcas


def test_the_docstring_examples():
    r = doctest.testmod(vfrcas)
    assert r.attempted > 0 and r.failed == 0


def test_help_shows_units_and_frames():
    for obj, words in ((vfrcas.Dms.step, ["pos_m", "x north", "s"]),
                       (vfrcas.Batch.step, ["(n, 3)", "m/s"]),
                       (vfrcas, ["x north, y east and z up", "headings in radians"])):
        doc = obj.__doc__ or ""
        for w in words:
            assert w in doc, (obj, w)
