"""Hyper-parameter search spaces of the LfO algorithms, in one place, for both search backends.

Each entry is a :class:`Param`: a constructor argument, its distribution and why it is
searched. :meth:`Param.suggest` draws it for an Optuna trial (``trial.suggest_*``,
``--backend local``), :meth:`Param.tune_domain` expresses it for Ray Tune (``tune.loguniform``,
``tune.choice``, ...; ``--backend ray``, where ``OptunaSearch`` converts it back to the same
Optuna distribution), and :meth:`Param.contains` says whether a value lies in it. Ranges are
centred on the paper's / the constructors' defaults (shown in each entry's ``default``), which
every space contains, so a search can always find the default configuration again.

Used by ``python -m benchmarks.tune``. Budgets (``n_timesteps``, BCO's ``n_random_steps``) are
not searched: they are the benchmark profile's.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, Literal

Kind = Literal["loguniform", "uniform", "int", "logint", "choice"]


@dataclasses.dataclass(frozen=True)
class Param:
    """One searched constructor argument.

    Attributes:
        name: the keyword argument of the algorithm's constructor.
        kind: ``loguniform`` / ``uniform`` (floats in ``[low, high]``), ``int`` / ``logint``
            (integers in ``[low, high]``, both ends included; ``logint`` log-uniform) or
            ``choice`` (one of ``choices``).
        low, high: bounds (both included) of the numeric kinds.
        choices: the values of ``choice`` (numbers, strings, booleans: what Optuna's
            categorical distribution accepts).
        default: the constructor's default, inside the space.
        doc: what it controls and why this range.
    """

    name: str
    kind: Kind
    doc: str
    low: float | None = None
    high: float | None = None
    choices: tuple[Any, ...] = ()
    default: Any = None

    def __post_init__(self) -> None:
        if self.kind == "choice":
            if not self.choices:
                raise ValueError(f"{self.name}: a choice needs choices")
        elif self.low is None or self.high is None or not self.low <= self.high:
            raise ValueError(f"{self.name}: needs low <= high, got {self.low}, {self.high}")
        if self.kind in ("loguniform", "logint") and (self.low or 0) <= 0:
            raise ValueError(f"{self.name}: a log scale needs low > 0")
        if self.default is not None and not self.contains(self.default):
            raise ValueError(f"{self.name}: default {self.default!r} lies outside the space")

    def suggest(self, trial: Any) -> Any:
        """Draw this parameter for an Optuna trial.

        Args:
            trial: an ``optuna.trial.Trial``.

        Returns:
            The value (``trial.suggest_float`` / ``suggest_int`` / ``suggest_categorical``).
        """
        if self.kind == "choice":
            return trial.suggest_categorical(self.name, list(self.choices))
        assert self.low is not None and self.high is not None
        if self.kind in ("loguniform", "uniform"):
            return trial.suggest_float(
                self.name, float(self.low), float(self.high), log=self.kind == "loguniform"
            )
        return trial.suggest_int(
            self.name, int(self.low), int(self.high), log=self.kind == "logint"
        )

    def tune_domain(self) -> Any:
        """This parameter as a Ray Tune search domain (imports ``ray``).

        Returns:
            ``tune.loguniform`` / ``tune.uniform`` / ``tune.randint`` / ``tune.lograndint``
            / ``tune.choice``; the integer domains' upper bound is exclusive in Ray, so it is
            ``high + 1`` there.
        """
        from ray import tune

        if self.kind == "choice":
            return tune.choice(list(self.choices))
        assert self.low is not None and self.high is not None
        if self.kind == "loguniform":
            return tune.loguniform(float(self.low), float(self.high))
        if self.kind == "uniform":
            return tune.uniform(float(self.low), float(self.high))
        if self.kind == "logint":
            return tune.lograndint(int(self.low), int(self.high) + 1)
        return tune.randint(int(self.low), int(self.high) + 1)

    def contains(self, value: Any) -> bool:
        """Whether ``value`` lies in this space (its type included).

        Args:
            value: a value drawn by either backend, or read back from a YAML file.

        Returns:
            ``True`` if it is one of the choices, or a number of the right kind within the
            bounds.
        """
        if self.kind == "choice":
            return any(type(value) is type(c) and value == c for c in self.choices)
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            return False
        assert self.low is not None and self.high is not None
        if self.kind in ("int", "logint") and value != int(value):
            return False
        if not math.isfinite(value):
            return False
        return self.low <= value <= self.high


def _lfo_common() -> list[Param]:
    """The arguments of the shared LfO loop (:class:`sail_sb3.common.lfo.LfOAlgorithm`)."""
    return [
        Param(
            "learning_rate",
            "loguniform",
            "Adam step size of pi (behavioural cloning on the inverse model's labels); "
            "paper 5e-4, searched over a decade and a half either way.",
            low=1e-4,
            high=3e-3,
            default=5e-4,
        ),
        Param(
            "idm_learning_rate",
            "loguniform",
            "Adam step size of the inverse dynamics model M; paper 5e-3.",
            low=5e-4,
            high=2e-2,
            default=5e-3,
        ),
        Param(
            "batch_size",
            "choice",
            "minibatch of pi's updates (teacher transitions labelled by M); paper 128.",
            choices=(32, 64, 128, 256),
            default=128,
        ),
        Param(
            "idm_batch_size",
            "choice",
            "minibatch of M's updates (the agent's own transitions); paper 128.",
            choices=(32, 64, 128, 256),
            default=128,
        ),
        Param(
            "policy_gradient_steps",
            "choice",
            "gradient steps of pi per iteration; more fits the labels better but costs time "
            "and can overfit M's mistakes; paper 500.",
            choices=(100, 250, 500, 1000),
            default=500,
        ),
        Param(
            "idm_gradient_steps",
            "choice",
            "gradient steps of M per iteration; paper 500.",
            choices=(100, 250, 500, 1000),
            default=500,
        ),
        Param(
            "policy_averaging",
            "choice",
            "weight of the running average of pi's iterates that acts and is saved; 0 (the "
            "paper's loop, the default) uses the last iterate, 0.9 averages over ~10 iterations.",
            choices=(0.0, 0.5, 0.8, 0.9),
            default=0.0,
        ),
    ]


def _n_steps() -> Param:
    return Param(
        "n_steps",
        "choice",
        "env steps of each post-demonstration rollout phase (between two training phases): "
        "shorter phases mean more, smaller iterations within the same budget; default 2048.",
        choices=(512, 1024, 2048, 4096),
        default=2048,
    )


def _space(params: list[Param]) -> dict[str, Param]:
    return {p.name: p for p in params}


#: The search space of each algorithm: ``{algo: {argument: Param}}``.
SEARCH_SPACES: dict[str, dict[str, Param]] = {
    "sail": _space(
        [
            *_lfo_common(),
            _n_steps(),
            Param(
                "adversarial_coef",
                "loguniform",
                "weight of the discriminator's (adversarial) term in pi's loss, relative to "
                "the cloning term; default 0.1. Too large and pi chases D, too small and the "
                "term does nothing.",
                low=0.01,
                high=1.0,
                default=0.1,
            ),
            Param(
                "generator_coef",
                "loguniform",
                "weight of the generator G's reconstruction loss (Eq. 2) in M's update; default 1.",
                low=0.1,
                high=10.0,
                default=1.0,
            ),
            Param(
                "disc_gradient_steps",
                "int",
                "gradient steps of the discriminator D per iteration; default 10. Many steps "
                "make D win (its gradient vanishes for pi), few leave it uninformative.",
                low=1,
                high=30,
                default=10,
            ),
            Param(
                "filter_threshold",
                "uniform",
                "D's probability above which an agent trajectory is kept as teacher-like "
                "(the self-imitation filter); default 0.5.",
                low=0.3,
                high=0.8,
                default=0.5,
            ),
        ]
    ),
    "iupe": _space([*_lfo_common(), _n_steps()]),
    # BCO's budget is its random phase (benchmarks.run: n_random_steps = the budget), so it
    # has no post-demonstration rollouts and n_steps does not apply.
    "bco": _space(_lfo_common()),
}


def search_space(algo: str) -> dict[str, Param]:
    """The search space of ``algo``.

    Args:
        algo: ``sail``, ``iupe`` or ``bco``.

    Returns:
        ``{argument: Param}``.

    Raises:
        ValueError: for an algorithm without a search space.
    """
    try:
        return SEARCH_SPACES[algo]
    except KeyError:
        raise ValueError(
            f"no search space for algorithm {algo!r}; known: {', '.join(sorted(SEARCH_SPACES))}"
        ) from None


def ray_param_space(algo: str, fixed: set[str] | frozenset[str] = frozenset()) -> dict[str, Any]:
    """``algo``'s space as Ray Tune domains (a Tuner's ``param_space``).

    Args:
        algo: the algorithm.
        fixed: arguments left out of the search (given a value by the user).

    Returns:
        ``{argument: tune domain}``.
    """
    return {n: p.tune_domain() for n, p in search_space(algo).items() if n not in fixed}


def default_point(
    algo: str, base_kwargs: dict[str, Any], fixed: set[str] | frozenset[str] = frozenset()
) -> dict[str, Any]:
    """The configuration a search starts from: the searched arguments at the values the
    benchmark would use without a search (the profile's where it sets one, else the
    constructor's default).

    Args:
        algo: the algorithm.
        base_kwargs: the constructor arguments under the trial's (profile, ``--kwargs``).
        fixed: arguments left out of the search.

    Returns:
        ``{argument: value}`` for every searched argument.

    Raises:
        ValueError: if a value the profile sets lies outside the search space (the search
            could not represent the default configuration).
    """
    point = {}
    for name, param in search_space(algo).items():
        if name in fixed:
            continue
        value = base_kwargs.get(name, param.default)
        if not param.contains(value):
            raise ValueError(
                f"{algo}'s {name} = {value!r} (the profile's) lies outside its search space; "
                "widen the space in benchmarks/search_spaces.py or fix it with --kwargs"
            )
        point[name] = value
    return point


def suggest_all(
    trial: Any, algo: str, fixed: set[str] | frozenset[str] = frozenset()
) -> dict[str, Any]:
    """Draw every parameter of ``algo``'s space for an Optuna trial.

    Args:
        trial: an ``optuna.trial.Trial``.
        algo: the algorithm.
        fixed: arguments left out of the search.

    Returns:
        ``{argument: value}``.
    """
    return {n: p.suggest(trial) for n, p in search_space(algo).items() if n not in fixed}
