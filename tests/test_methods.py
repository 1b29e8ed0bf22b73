"""cosmo.methods: the method registry, and the benchmarks' method rows built from it."""

from __future__ import annotations

import pytest

from benchmarks.lib.rows import ROWS, method_rows, named_rows
from cosmo.methods import METHODS, Method, method, names


def test_each_kind_reads_its_model_folders() -> None:
    assert method("cosmo").weights == ("local", "global") and method("baseline2").weights == ("local", "baseline2")
    assert method("vae").weights == ("vae",) and method("slerp").weights == ()
    assert names("parametric") == ("vae", "gan")
    with pytest.raises(ValueError, match="unknown method 'bogus'"):
        method("bogus")
    with pytest.raises(ValueError, match="model folder"):
        Method("linear", "raw-transition", "linear", "linear")


def test_rows_are_the_methods_at_their_default_variant_cosmo_as_the_paper_composes_it_and_improved_rivals() -> None:
    composing = [m for m in list(METHODS)[1:] if method(m).kind != "parametric"]
    assert [r.name for r in method_rows()] == ["cosmo", "cosmo-paper", "vae", "gan", *(n for m in composing for n in (m, f"{m}-improved"))]
    paper = ROWS["cosmo-paper"]
    assert (paper.method, paper.variant, paper.weights) == ("cosmo", "paper", ("local", "global"))
    assert all(ROWS[m].variant == "paper" for m in METHODS if m != "cosmo") and ROWS["cosmo"].variant == "improved"
    # every rival that composes references also runs with the whole improved variant, under its own name
    for m in composing:
        row = ROWS[f"{m}-improved"]
        assert (row.method, row.variant, row.weights) == (m, "improved", method(m).weights)
    assert "vae-improved" not in ROWS and "gan-improved" not in ROWS
    assert [r.label for r in named_rows("cosmo-paper", "vae")] == ["COSMO (paper)", "VAE"]
    with pytest.raises(KeyError, match="no method row"):
        named_rows("mocap")
