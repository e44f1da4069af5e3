"""Control laws of Ye et al. (2004), one module per law; pure numpy (no mujoco).

==============  =====================================  ==================================
law             class                                  paper
==============  =====================================  ==================================
``eq8``         resolved_rate.ResolvedRateController   eq. (8), Fig. 7
``roll_only``   roll_only.RollOnlyController           eq. (13) with u1 = 0, Fig. 8
``composite``   composite.CompositeController          eq. (11)-(14), Fig. 9-10
``null_space``  null_space.NullSpaceController         eq. (15), Fig. 11
``grouped``     grouped.GroupedAlternationController   section 5, Fig. 12
``serpenoid``   serpenoid.SerpenoidController          not in the paper: the passive-wheel
                                                       snake's gait (Hirose's serpenoid)
==============  =====================================  ==================================
"""

from __future__ import annotations

from typing import Any

from controllers.base import Controller
from controllers.composite import CompositeController
from controllers.grouped import GroupedAlternationController
from controllers.null_space import NullSpaceController
from controllers.resolved_rate import ResolvedRateController
from controllers.roll_only import RollOnlyController
from controllers.serpenoid import SerpenoidController

__all__ = ["LAWS", "make_controller"]

LAWS: dict[str, type[Controller]] = {
    "eq8": ResolvedRateController,
    "roll_only": RollOnlyController,
    "composite": CompositeController,
    "null_space": NullSpaceController,
    "grouped": GroupedAlternationController,
    "serpenoid": SerpenoidController,
}


def make_controller(law: str, **kwargs: Any) -> Controller:
    """Instantiate the control law ``law`` (a key of LAWS) with keyword arguments of its class."""
    if law not in LAWS:
        raise ValueError(f"unknown control law {law!r}; known: {sorted(LAWS)}")
    try:
        return LAWS[law](**kwargs)
    except TypeError as exc:  # unknown option name
        raise ValueError(f"bad options for control law {law!r}: {exc}") from None
