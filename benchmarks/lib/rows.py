"""The method rows of the benchmarks' tables, built from the registry (cosmo.methods): every method
at its default variant; beside a method shipped improved (COSMO), its paper variant (`cosmo-paper`);
beside each composition and raw-transition rival (published as the paper has it), the same rival with
the whole improved variant (`<method>-improved`: gait-phase retrieval, residual style transfer where
it applies, the clean-up), so that COSMO's gains can be split into the network's and the clean-up's.
The parametric rivals (VAE, GAN) compose nothing for the improved variant to act on. The held-out
mocap rows are each study's own."""

from __future__ import annotations

from dataclasses import dataclass

from cosmo.methods import REGISTRY, Variant, method


@dataclass(frozen=True)
class Row:
    """One generator of a benchmark's tables: a registered method at one variant."""

    name: str
    """The row's name in the results: the method's, <method>-paper for a shipped method's paper variant,
    <method>-improved for a rival's improved variant."""
    method: str
    """The cosmo.generate method."""
    variant: Variant
    """The variant it runs as."""
    label: str
    """How tables name it (the registry's label; for an improved method's two rows, which variant)."""

    @property
    def weights(self) -> tuple[str, ...]:
        """The model folders (under --models) its generation reads."""
        return method(self.method).weights


def method_rows() -> tuple[Row, ...]:
    """Every registered method at its default variant, in the registry's order; a method whose
    default is the improved variant is followed by its paper variant, a composition or raw-transition
    rival by its improved variant."""
    rows: list[Row] = []
    for m in REGISTRY:
        if m.default_variant == "improved":  # the shipped generator, and the paper's beside it
            rows.append(Row(m.name, m.name, "improved", f"{m.name.upper()} (improved, shipped)"))
            rows.append(Row(f"{m.name}-paper", m.name, "paper", f"{m.name.upper()} (paper)"))
        else:
            rows.append(Row(m.name, m.name, m.default_variant, m.label))
            if m.kind != "parametric":
                rows.append(Row(f"{m.name}-improved", m.name, "improved", f"{m.label} (improved)"))
    return tuple(rows)


ROWS: dict[str, Row] = {r.name: r for r in method_rows()}


def named_rows(*names: str) -> tuple[Row, ...]:
    """The rows `names`, in that order; KeyError for a name that is no row."""
    unknown = [n for n in names if n not in ROWS]
    if unknown:
        raise KeyError(f"no method row {unknown}; rows: {list(ROWS)}")
    return tuple(ROWS[n] for n in names)
