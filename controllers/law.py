"""What a control law declares, in its own module: a :class:`LawSpec` named ``LAW``.

A law module (one file in ``controllers/``) holds everything about its law:

* ``name`` (the key of ``controllers.LAWS`` and of ``[controller] law`` in scenario files) and the paper's
  reference;
* its options: a frozen dataclass derived from :class:`LawOptions` (defaults, units, validation in
  ``__post_init__``; ``solve`` is every law's damped-solve setting);
* the compiled law (for the laws of the paper): ``pack`` turns the options into what compiled code receives,
  a :class:`Packed` (a compile-time ``tag``, a float64 array and two int64 index arrays, laid out by the law
  module itself), and ``command`` is the njit kernel every loop calls with the uniform signature

      command(tag, common, floats, index_a, index_b, state, omega, phi, v, A, B)
          -> (u (2n,) rad/s, damped, sigma_min [m], det_ATA_motion [m^2])

  (``common``: controllers.base.common_parameters; ``v``: eq. (8)'s head-velocity command; ``A``, ``B``:
  eq. (6) at the state);
* optionally, ``command_into`` and ``workspace``: the same kernel working in buffers the compiled loops make
  once per run, ``workspace(tag, floats, index_a, index_b, n) -> work`` (any tuple of arrays) and
  ``command_into(tag, common, floats, index_a, index_b, state, omega, phi, v, A, B, work, u)
  -> (damped, sigma_min, det_ATA_motion)``, writing u (2n,) rad/s: the same arithmetic as ``command`` (so the
  same u to the bit) without allocating per call. The ideal loop calls it from a kernel that counts no
  references (snake.core.jit.njit_borrowing), so it returns no array; it may be a borrowing kernel itself
  (the composite law's is). A law without them runs its ``command`` in the compiled loops too (its u copied
  into the loop's buffer by controllers.compiled.command_into_buffer);
* its discrete state, where it has one (section 5's motion group): an int64 ``state`` (-1 = none) that
  ``initial_state(packed, A)`` sets at the start of a run and the njit kernel
  ``advance(tag, common, floats, index_a, index_b, state, A) -> state`` updates once per control step;
* or, for a law without a kernel, ``python``: a class with the protocol of a user law
  (controllers.python_law): ``compute(s) -> u``, run through the loops' Python path.

controllers.registry finds every module of the package that defines ``LAW`` and builds ``LAWS`` from them;
controllers.compiled dispatches on the tag's type, so nothing else lists the laws. ``docs/laws.md`` walks through
adding one.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np

from controllers.base import Geometry, SolveSettings

__all__ = ["LawOptions", "LawSpec", "Packed", "NO_INDEX"]

NO_INDEX = np.zeros(0, dtype=np.int64)


@dataclass(frozen=True, kw_only=True)
class LawOptions:
    """Options every law takes. solve: the damped least-squares settings of its pseudo-inverses."""

    solve: SolveSettings = field(default_factory=SolveSettings)

    def validate(self, geometry: Geometry) -> None:
        """Checks that need the snake's geometry (configuration rows, groups); ValueError naming the option."""

    @classmethod
    def option_names(cls) -> tuple[str, ...]:
        """The keyword options of this law (scenario-file keys besides ``law``)."""
        return tuple(f.name for f in dataclasses.fields(cls) if f.init)


class Packed(NamedTuple):
    """A law's options as compiled code receives them. tag: a NamedTuple instance whose *type* selects the law
    (and its compiled variant) when a loop is compiled; floats: (k,) float64; index_a, index_b: int64 index
    arrays (configuration rows, groups), each laid out and read by the law's own module."""

    tag: Any
    floats: np.ndarray
    index_a: np.ndarray = NO_INDEX
    index_b: np.ndarray = NO_INDEX


@dataclass(frozen=True, kw_only=True)
class LawSpec:
    """Everything the loops, the registry and the tools need to know about one law (module docstring).

    name: registry key; paper: the equations and figure it reproduces; options: its LawOptions subclass;
    pack(options, geometry) -> Packed and command (njit) for a compiled law; advance (njit) and
    initial_state(packed, A) -> int for a law with a discrete state; command_into and workspace (njit,
    optional) the buffered form of command (module docstring); python: a class with the user-law protocol
    (controllers.python_law) for a law without a kernel (then ``options`` is that class itself: its fields are
    the options); tags: every tag class ``pack`` may return (compiled dispatch maps them back to this spec);
    order: position in listings; compile_scenarios: catalog scenarios or example files whose ideal closed loop
    ``python -m snake compile`` runs for this law ahead of time (their MuJoCo loop too where ``compile_mujoco``);
    compile_units: extra snake sizes compiled for the first scenario (a law whose solve changes with n);
    robot: the robot those scenarios run ("omni", or "wheeled" for the passive-wheel snake's gait).
    """

    name: str
    paper: str
    options: type
    pack: Callable[[Any, Geometry], Packed] | None = None
    command: Any = None
    command_into: Any = None
    workspace: Any = None
    advance: Any = None
    initial_state: Callable[[Packed, np.ndarray], int] | None = None
    python: type | None = None
    tags: tuple[type, ...] = ()
    order: int = 100
    compile_scenarios: tuple[str, ...] = ()
    compile_mujoco: bool = False
    compile_units: tuple[int, ...] = ()
    robot: str = "omni"

    def __post_init__(self) -> None:
        if (self.command is None) == (self.python is None):
            raise ValueError(f"law {self.name!r}: give exactly one of command (compiled) and python")
        if self.command is not None and (self.pack is None or not self.tags):
            raise ValueError(f"law {self.name!r}: a compiled law needs pack and its tag classes")
        if (self.command_into is None) != (self.workspace is None):
            raise ValueError(f"law {self.name!r}: command_into needs its workspace and the other way round")
        if self.command_into is not None and self.command is None:
            raise ValueError(f"law {self.name!r}: command_into is the buffered form of command: give both")
        if (self.advance is None) != (self.initial_state is None):
            raise ValueError(f"law {self.name!r}: a discrete state needs both advance and initial_state")

    @property
    def compiled(self) -> bool:
        """Whether the law has a kernel (the compiled loops run it); else it runs through the Python path."""
        return self.command is not None

    @property
    def has_state(self) -> bool:
        """Whether the law has a discrete state (advance, initial_state)."""
        return self.advance is not None

    def make_options(self, **options: Any) -> Any:
        """This law's options from keywords; ValueError naming an unknown option or a bad value."""
        if dataclasses.is_dataclass(self.options):
            allowed = [f.name for f in dataclasses.fields(self.options) if f.init]
        else:  # a user law's class: its constructor decides
            allowed = list(options)
        unknown = [k for k in options if k not in allowed]
        if unknown:
            raise ValueError(f"{unknown[0]} is not an option of law {self.name!r} (unknown key); allowed: "
                             f"{', '.join(allowed)}")
        try:
            return self.options(**options)
        except TypeError as exc:
            raise ValueError(f"bad options for control law {self.name!r}: {exc}") from None
