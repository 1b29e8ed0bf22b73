"""The generation methods of `python -m cosmo.generate`, each described once: what kind of
generator it is, which model folders (under --models) it reads, how tables name it and the variant
it runs as by default. cosmo.generate and the benchmarks take the method list from here."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal, get_args

Kind = Literal["composition", "raw-transition", "parametric"]
Variant = Literal["improved", "paper"]
MethodName = Literal["cosmo", "vae", "gan", "baseline1", "baseline2", "baseline3", "copy-paste", "linear", "slerp", "zero-velocity"]
#: The model folder of COSMO's local (content/style) network, read by every composition method.
LOCAL = "local"


@dataclass(frozen=True)
class Method:
    """One generation method."""

    name: MethodName
    """Its `--method` name (and its row name in the benchmarks' tables)."""
    kind: Kind
    """'composition': COSMO's local composition of the references, the transitions filled by a transition
    network; 'raw-transition': the references as retrieved, joined by a classical fill or copied end to end;
    'parametric': a recurrent model rolled forward from s_0 (it does not see s_L)."""
    model: str | None
    """The model folder of its transition network ('composition') or of its model ('parametric'); None for a
    raw transition."""
    label: str
    """How tables and plots name it."""
    default_variant: Variant = "paper"
    """The variant it runs as unless asked: the rivals as published."""

    def __post_init__(self) -> None:
        if (self.model is None) != (self.kind == "raw-transition"):
            raise ValueError(f"method {self.name}: a model folder goes with every kind but raw-transition")

    @property
    def weights(self) -> tuple[str, ...]:
        """The model folders (under --models) its generation reads."""
        if self.model is None:
            return ()
        return (LOCAL, self.model) if self.kind == "composition" else (self.model,)


#: Every method, in the order of the benchmarks' tables: COSMO, the parametric rivals, its ablations
#: Baseline1-3 (cosmo.models.transition.BASELINE_SWITCHES) and the raw transitions.
REGISTRY: tuple[Method, ...] = (
    Method("cosmo", "composition", "global", "COSMO (bi-directional + goal)", default_variant="improved"),
    Method("vae", "parametric", "vae", "VAE"),
    Method("gan", "parametric", "gan", "GAN"),
    Method("baseline1", "composition", "baseline1", "Baseline1 (forward)"),
    Method("baseline2", "composition", "baseline2", "Baseline2 (forward + goal)"),
    Method("baseline3", "composition", "baseline3", "Baseline3 (bi-directional, no goal)"),
    Method("copy-paste", "raw-transition", None, "copy-paste"),
    Method("linear", "raw-transition", None, "linear"),
    Method("slerp", "raw-transition", None, "SLERP"),
    Method("zero-velocity", "raw-transition", None, "zero-velocity"),
)
METHODS: dict[str, Method] = {m.name: m for m in REGISTRY}
assert tuple(METHODS) == get_args(MethodName)


def names(kind: Kind | None = None) -> tuple[str, ...]:
    """The names of the methods of `kind` (default: all), in REGISTRY's order."""
    return tuple(m.name for m in REGISTRY if kind is None or m.kind == kind)


def method(name: str) -> Method:
    """The registered method `name`; ValueError naming the valid ones for any other."""
    if name not in METHODS:
        raise ValueError(f"unknown method {name!r}; valid: {list(METHODS)}")
    return METHODS[name]
