"""The course's worlds, which are Gymnasium environments, and Gymnasium's in tdlib.

Every world is a ``gymnasium.Env`` (``check_env`` passes on each; ``import tdlib``
registers them as ``tdlib/CleaningRobot-v0`` and others, see ``GYMNASIUM_IDS``), and
``from_gymnasium`` turns a Gymnasium environment with a transition table ``P`` (the
toy-text ones: FrozenLake, CliffWalking, Taxi) into a tdlib world for the engine.

A state is an int in ``[0, n_states)``: the cells of the map in reading order (row 0 at
the top, as the post's code stores its grid). Learners see cells as ``(x, y)`` in the
post's coordinates (1-based, x to the right, y up); :meth:`GridWorld.to_state` and
:meth:`GridWorld.to_cell` are the one place that converts.

Every cell is a state, the obstacle included, so ``U.reshape(n_rows, n_cols)`` is the
picture; the obstacle, cliff cells and the terminals are boolean masks (``env.obstacle``,
``env.cliff``, ``env.terminal``), never sentinel values inside value arrays.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Mapping, Sequence
from typing import Any, NamedTuple

import gymnasium
import numpy as np
from gymnasium import spaces
from numba.extending import register_jitable

from tdlib.validation import check_in_range, check_index, check_positive_int

UP, RIGHT, DOWN, LEFT = 0, 1, 2, 3
ACTION_NAMES = ("UP", "RIGHT", "DOWN", "LEFT")
ACTION_ARROWS = ("^", ">", "v", "<")
# Which way each action points, (dx, dy) in the post's coordinates (y up), for the pictures.
ACTION_XY = ((0, 1), (1, 0), (0, -1), (-1, 0))

# (row, col) displacement of each action; row 0 is the top row.
_MOVES = ((-1, 0), (0, 1), (1, 0), (0, -1))
_PERPENDICULAR = ((LEFT, RIGHT), (UP, DOWN), (RIGHT, LEFT), (DOWN, UP))

MAP_FREE, MAP_START, MAP_OBSTACLE = ".", "S", "#"


class Outcomes(NamedTuple):
    """A world's transition table as arrays, the bundle the compiled loops take.

    ``prob``, ``next_state``, ``reward``, ``reward_sd`` and ``terminated`` have shape
    ``(n_states, n_actions, n_outcomes)``, zero-padded; outcome i of ``(s, a)`` happens
    with ``prob[s, a, i]``, leads to ``next_state[s, a, i]`` and pays ``reward[s, a, i]``
    plus, where ``reward_sd`` is above 0, Normal(0, ``reward_sd``) noise. ``n_actions``,
    shape ``(n_states,)``: state s has the actions ``0 .. n_actions[s] - 1``. ``noisy``:
    whether any reward is random (checked first, so that worlds without random rewards,
    the grids, sample as fast as before).
    """

    prob: np.ndarray
    next_state: np.ndarray
    reward: np.ndarray
    reward_sd: np.ndarray
    terminated: np.ndarray
    n_actions: np.ndarray
    noisy: bool


class TabularWorld(gymnasium.Env):
    """A finite world given by its transition table: a Gymnasium environment.

    The base of every world of the course: ``GridWorld`` builds its table from a map,
    ``maximization_bias`` writes it out. Subclasses set the attributes below and call
    ``_tabulate_outcomes()``.

    Attributes:
        n_states, n_actions: sizes (``n_actions``: the most actions any state has).
        P: ``P[s][a] = [(prob, next_state, reward, terminated), ...]`` (Gymnasium's
            toy-text table) for ``a`` in ``range(len(P[s]))``: a state may have fewer
            actions than ``n_actions``. A random reward is listed by its mean.
        reward_sd: standard deviation of the reward of each ``(s, a)``, shape
            ``(n_states, n_actions)`` (0: deterministic).
        terminal: mask of the terminal states, shape ``(n_states,)``.
        start_state: the state an episode starts in, unless it explores.
        outcomes: the table as an ``Outcomes`` bundle, for the loops that numba compiles.
        np_random: the generator ``reset`` / ``step`` draw from (Gymnasium's: ``reset(seed=)``
            reseeds it).
        observation_space, action_space: ``Discrete(n_states)``, ``Discrete(n_actions)``.
        render_mode: ``"ansi"`` (``render()`` returns the text picture), ``"rgb_array"``
            (an image drawn by ``tdlib.plotting``) or None (text, as ``"ansi"``).
    """

    metadata = {"render_modes": ["ansi", "rgb_array"], "render_fps": 4}
    render_mode: str | None = None
    action_names: Sequence[str] = ACTION_NAMES
    action_xy: Sequence[tuple[int, int]] = ACTION_XY
    stay_on_missing_actions: bool = False
    n_actions: int
    n_states: int
    P: list
    terminal: np.ndarray
    start_state: int
    max_steps: int = 1000

    @property
    def blocked(self) -> np.ndarray:
        """Mask of the states the agent is never in (none, unless a subclass has some)."""
        return np.zeros(self.n_states, dtype=bool)

    @property
    def nonterminal(self) -> np.ndarray:
        """Mask of the states an episode can be in: neither terminal nor blocked."""
        return ~self.terminal & ~self.blocked

    @property
    def nonterminal_states(self) -> np.ndarray:
        """The states an episode can be in, ascending, shape ``(n_nonterminal,)``."""
        return np.flatnonzero(self.nonterminal)

    @property
    def n_actions_at(self) -> np.ndarray:
        """How many actions each state has, shape ``(n_states,)``: state s has the
        actions ``0 .. n_actions_at[s] - 1``."""
        return self.outcomes.n_actions

    @property
    def action_mask(self) -> np.ndarray:
        """Which actions each state has, shape ``(n_states, n_actions)``."""
        return np.arange(self.n_actions) < self.n_actions_at[:, None]

    def start_candidates(self, exploring_starts: bool) -> np.ndarray:
        """The states an episode may start in: all non-terminal states with exploring
        starts, else the start state; int64, for ``exploring_start`` and the engine."""
        if exploring_starts:
            return self.nonterminal_states
        return np.array([self.start_state], dtype=np.int64)

    def _tabulate_outcomes(self, reward_sd: np.ndarray | None = None) -> None:
        """Build ``outcomes`` (and the ``outcome_*`` arrays ``tdlib.dp`` reads) from ``P``,
        and Gymnasium's spaces."""
        self.observation_space = spaces.Discrete(self.n_states)
        self.action_space = spaces.Discrete(self.n_actions)
        k = max(len(outs) for row in self.P for outs in row)
        shape = (self.n_states, self.n_actions, k)
        self.reward_sd = (
            np.zeros((self.n_states, self.n_actions)) if reward_sd is None else reward_sd
        )
        self.outcome_prob = np.zeros(shape)
        self.outcome_next = np.zeros(shape, dtype=np.int64)
        self.outcome_reward = np.zeros(shape)
        self.outcome_terminated = np.zeros(shape, dtype=np.bool_)
        for s, row in enumerate(self.P):
            for a, outs in enumerate(row):
                for i, (p, n, r, t) in enumerate(outs):
                    self.outcome_prob[s, a, i] = p
                    self.outcome_next[s, a, i] = n
                    self.outcome_reward[s, a, i] = r
                    self.outcome_terminated[s, a, i] = t
                self.outcome_next[s, a, len(outs) :] = outs[-1][1]
        self.outcomes = Outcomes(
            self.outcome_prob,
            self.outcome_next,
            self.outcome_reward,
            np.repeat(self.reward_sd[:, :, None], k, axis=2),
            self.outcome_terminated,
            np.array([len(row) for row in self.P], dtype=np.int64),
            bool((self.reward_sd > 0).any()),
        )

    def _info(self, state: int) -> dict[str, Any]:
        if self.stay_on_missing_actions:
            return {"action_mask": self.action_mask[state].astype(np.int8)}
        return {}

    def _start_option(self, start: Any) -> int:
        return check_index("start", start, self.n_states)

    # ------------------------------------------------------------ Gymnasium API
    def reset(
        self, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[int, dict[str, Any]]:
        """Start an episode.

        Args:
            seed: reseeds ``env.np_random`` (a ``np.random.Generator``) when given, as
                ``gymnasium.Env.reset`` does.
            options: ``{"exploring_starts": True}`` draws the start uniformly among the
                non-terminal states; ``{"start": ...}`` starts there (a grid takes a
                cell ``(x, y)``, other worlds a state). Default: the start state, or one
                drawn uniformly from ``start_candidates(False)`` where a world has
                several (Taxi from Gymnasium).

        Returns:
            ``(state, info)``; a grid's ``info`` is ``{"cell": (x, y)}``.
        """
        super().reset(seed=seed)
        options = dict(options or {})
        unknown = set(options) - {"exploring_starts", "start"}
        if unknown:
            raise ValueError(
                f"options may hold 'exploring_starts' and 'start', got {sorted(unknown)!r}"
            )
        if options.get("start") is not None and not options.get("exploring_starts"):
            state = self._start_option(options["start"])
            if self.terminal[state]:
                raise ValueError(f"start {options['start']!r} is a terminal state")
        else:  # as the engine starts its episodes: no draw when there is one start
            explore = bool(options.get("exploring_starts"))
            state = int(exploring_start(self.start_candidates(explore), self.np_random))
        self._state, self._elapsed = state, 0
        return state, self._info(state)

    def render(self, state: int | None = None) -> str | np.ndarray:
        """The world at ``state`` (default: the current state), as ``render_mode`` asks:
        text, or with ``"rgb_array"`` an image of shape ``(height, width, 3)``, uint8."""
        if state is None:
            state = self._state
        if self.render_mode == "rgb_array":
            from tdlib.plotting import world_image  # matplotlib only when asked for

            return world_image(self, state)
        return self.render_text(state)

    def render_text(self, state: int | None) -> str:
        """The world as text: the state's number (a grid draws its map)."""
        return f"{self.name}: state {state}"

    def step(self, action: int) -> tuple[int, float, bool, bool, dict[str, Any]]:
        """Take ``action`` and sample the outcome with ``env.np_random``.

        Returns:
            ``(state, reward, terminated, truncated, info)``.

        An action of ``action_space`` that the current state does not have (only the
        maximization-bias world has such states) raises, unless ``stay_on_missing_actions``
        is set, as ``gymnasium.make`` sets it: then the agent stays where it is, with
        reward 0, since Gymnasium requires every action of a ``Discrete`` space to be
        valid in every state (Taxi treats its illegal moves alike); ``info["action_mask"]``
        then says which actions are the state's own.

        Raises:
            ValueError: for an action the current state does not have (see above), or a
                step before ``reset`` or after the episode ended.
        """
        if self._state is None:
            raise ValueError("step() called before reset(); call env.reset() first")
        own = int(self.n_actions_at[self._state])
        action = check_index(
            "action", action, self.n_actions if self.stay_on_missing_actions else own
        )
        if self.terminal[self._state] or self._elapsed >= self.max_steps:
            raise ValueError(
                f"step() called after the episode ended (in state {self._state}, "
                f"after {self._elapsed} steps); call env.reset() first"
            )
        if action >= own:
            nxt, reward, terminated = self._state, 0.0, False
        else:
            nxt, reward, terminated = sample_transition(
                self.outcomes, self._state, action, self.np_random
            )
        self._state = int(nxt)
        self._elapsed += 1
        truncated = not terminated and self._elapsed >= self.max_steps
        return self._state, float(reward), bool(terminated), truncated, self._info(self._state)


class GridCoordinates:
    """Cells, text pictures and tables of a world laid out as a grid: the part of
    ``GridWorld`` that a grid from Gymnasium (``from_gymnasium``) shares.

    Needs ``n_rows``, ``n_cols``, ``grid`` (the map's rows), the ``obstacle``, ``cliff`` and
    ``terminal`` masks and ``action_arrows`` (one character per action).
    """

    n_rows: int
    n_cols: int
    grid: Sequence[str]
    obstacle: np.ndarray
    cliff: np.ndarray
    action_arrows: Sequence[str] = ACTION_ARROWS

    # ----------------------------------------------------------------- coordinates
    def to_state(self, cell: tuple[int, int]) -> int:
        """The state of cell ``(x, y)`` in the post's coordinates (1-based, y up).

        Raises:
            ValueError: if the cell is not two integers, lies off the grid, or is the obstacle
                or a cliff.
        """
        try:
            x, y = cell
            ok = int(x) == x and int(y) == y
        except (TypeError, ValueError):
            ok = False
        if not ok:
            raise ValueError(f"cell must be a pair of integers (x, y), got {cell!r}")
        if not (1 <= x <= self.n_cols and 1 <= y <= self.n_rows):
            raise ValueError(
                f"cell {tuple(cell)!r} is off the grid: x must be in [1, {self.n_cols}] "
                f"and y in [1, {self.n_rows}]"
            )
        state = (self.n_rows - int(y)) * self.n_cols + (int(x) - 1)
        if self.blocked[state]:
            kind = "the obstacle" if self.obstacle[state] else "a cliff cell"
            raise ValueError(f"cell {tuple(cell)!r} is {kind}, not a state the agent can be in")
        return state

    def to_cell(self, state: int) -> tuple[int, int]:
        """The post's ``(x, y)`` of ``state``."""
        state = check_index("state", state, self.n_states)
        row, col = divmod(state, self.n_cols)
        return col + 1, self.n_rows - row

    def to_row_col(self, state: int) -> tuple[int, int]:
        """``(row, col)`` of ``state`` in the stored grid, row 0 at the top (for drawing)."""
        return divmod(check_index("state", state, self.n_states), self.n_cols)

    @property
    def blocked(self) -> np.ndarray:
        """Mask of the cells the agent is never in: the obstacle and cliff cells."""
        return self.obstacle | self.cliff

    def _info(self, state: int) -> dict[str, Any]:
        return {"cell": self.to_cell(state)}

    def _start_option(self, start: Any) -> int:
        return self.to_state(start)

    # ------------------------------------------------------------------- text
    def render_text(self, state: int | None) -> str:
        """The map as text in the post's layout, with ``R`` at ``state`` (None: no robot),
        y labels on the left and x below."""
        lines = []
        for row in range(self.n_rows):
            chars = (
                "R" if row * self.n_cols + col == state else self.grid[row][col]
                for col in range(self.n_cols)
            )
            lines.append(f"y={self.n_rows - row} " + "".join(f"{c:^5}" for c in chars))
        lines.append("    " + "".join(f"{f'x={c + 1}':^5}" for c in range(self.n_cols)))
        return "\n".join(lines)

    def format_values(self, U: np.ndarray, decimals: int = 3) -> str:
        """``U`` (shape ``(n_states,)``) as a text table in the grid's layout; the obstacle
        prints as ``###``, cliff cells as ``~~~``."""
        U = self._check_vector("U", U)
        width = decimals + 3 + int(np.log10(max(1.0, np.abs(U[~self.blocked]).max())))
        rows = []
        for r in range(self.n_rows):
            cells = []
            for c in range(self.n_cols):
                s = r * self.n_cols + c
                mark = "#" if self.obstacle[s] else "~" if self.cliff[s] else ""
                text = mark * min(width, 3) if mark else f"{U[s]:.{decimals}f}"
                cells.append(text.rjust(width))
            rows.append("  ".join(cells))
        return "\n".join(rows)

    def format_policy(self, policy: np.ndarray) -> str:
        """An action per state (shape ``(n_states,)``) as arrows; ``*`` terminal, ``#`` obstacle,
        ``C`` cliff."""
        policy = self._check_vector("policy", policy)
        rows = []
        for r in range(self.n_rows):
            cells = []
            for c in range(self.n_cols):
                s = r * self.n_cols + c
                cells.append(
                    "#"
                    if self.obstacle[s]
                    else "C"
                    if self.cliff[s]
                    else "*"
                    if self.terminal[s]
                    else self.action_arrows[check_index("action", policy[s], self.n_actions)]
                )
            rows.append(" ".join(cells))
        return "\n".join(rows)

    def _check_vector(self, name: str, x: np.ndarray) -> np.ndarray:
        x = np.asarray(x)
        if x.shape != (self.n_states,):
            raise ValueError(f"{name} must have shape ({self.n_states},), got {x.shape}")
        return x


class GridWorld(GridCoordinates, TabularWorld):
    """A grid world built from a text map, with Gymnasium's environment interface.

    Description:
        The agent moves between the cells of a rectangular map. The commanded move
        happens with probability ``1 - slip``; each of the two perpendicular moves
        happens with ``slip / 2``. A move into the border or the obstacle leaves the
        agent where it is. (Russell & Norvig 2010, section 17.1; the post, part 1.)

    Actions:
        ``UP, RIGHT, DOWN, LEFT = 0, 1, 2, 3`` (the post's order).

    Observations:
        The state, an int in ``[0, n_states)``: ``row * n_cols + col`` with row 0 at the
        top. ``to_cell(state)`` gives the post's ``(x, y)``.

    Rewards:
        Received on entering a cell: ``step_reward`` for a non-terminal cell (bumping
        into a wall re-enters the same cell), ``terminal_rewards[char]`` for a terminal.
        Stepping into a cliff cell pays ``cliffs[char]`` and puts the agent back on the
        start, without ending the episode (Sutton & Barto 2018, Example 6.6).

    Episode end:
        ``terminated`` on entering a terminal cell; ``truncated`` after ``max_steps``
        steps (the post's code caps episodes at 1000).

    Arguments:
        grid: rows of the map, top row first. ``.`` free, ``S`` start (exactly one),
            ``#`` obstacle, one character per terminal kind (``terminal_rewards``) and per
            cliff kind (``cliffs``).
        step_reward: reward for entering a non-terminal cell.
        slip: probability that the move goes perpendicular instead, in [0, 1).
        terminal_rewards: map character -> reward of that terminal,
            default ``{"+": 1.0, "-": -1.0}``.
        cliffs: map character -> reward for stepping into such a cell, default none.
        max_steps: episode length at which ``step`` reports ``truncated``.

    Attributes:
        n_states, n_actions, n_rows, n_cols: sizes.
        terminal, obstacle, cliff: boolean masks, shape ``(n_states,)``; ``blocked`` is
            obstacle or cliff: the cells the agent is never in.
        cell_reward: reward for entering each state, shape ``(n_states,)``.
        start_state: the ``S`` cell's state.
        P: ``P[s][a] = [(prob, next_state, reward, terminated), ...]`` (Gymnasium's
            toy-text table), the one description used by the simulator and by ``tdlib.dp``.
        outcome_prob, outcome_next, outcome_reward, outcome_terminated: the same table as
            arrays of shape ``(n_states, n_actions, n_outcomes)``, zero-padded, for loops
            that numba compiles.
    """

    n_actions = 4

    def __init__(
        self,
        grid: Sequence[str],
        *,
        step_reward: float = -0.04,
        slip: float = 0.2,
        terminal_rewards: Mapping[str, float] | None = None,
        cliffs: Mapping[str, float] | None = None,
        max_steps: int = 1000,
        name: str = "grid world",
    ) -> None:
        terminal_rewards = dict(
            {"+": 1.0, "-": -1.0} if terminal_rewards is None else terminal_rewards
        )
        self.cliffs = dict(cliffs or {})
        self.grid = _check_map(grid, terminal_rewards, self.cliffs)
        self.name = name
        self.step_reward = check_in_range("step_reward", step_reward, -1e6, 1e6)
        self.slip = check_in_range("slip", slip, 0.0, 1.0, high_open=True)
        self.max_steps = int(max_steps)
        self.terminal_rewards = terminal_rewards
        self.n_rows, self.n_cols = len(self.grid), len(self.grid[0])
        self.n_states = self.n_rows * self.n_cols
        chars = [c for row in self.grid for c in row]
        self.obstacle = np.array([c == MAP_OBSTACLE for c in chars])
        self.cliff = np.array([c in self.cliffs for c in chars])
        self.terminal = np.array([c in terminal_rewards for c in chars])
        self.start_state = chars.index(MAP_START)
        self.cell_reward = np.array([self._reward_of(c) for c in chars])
        self.P = self._transition_table()
        self._tabulate_outcomes()
        self._state: int | None = None
        self._elapsed = 0

    def _reward_of(self, char: str) -> float:
        """The reward for entering a cell marked ``char`` (0 for the obstacle, never entered)."""
        if char in self.terminal_rewards:
            return float(self.terminal_rewards[char])
        if char in self.cliffs:
            return float(self.cliffs[char])
        return 0.0 if char == MAP_OBSTACLE else self.step_reward

    # ------------------------------------------------------------------ dynamics
    def _move(self, state: int, action: int) -> int:
        row, col = divmod(state, self.n_cols)
        drow, dcol = _MOVES[action]
        r, c = row + drow, col + dcol
        if (
            not (0 <= r < self.n_rows and 0 <= c < self.n_cols)
            or self.obstacle[r * self.n_cols + c]
        ):
            return state
        return r * self.n_cols + c

    def _transition_table(self) -> list[list[list[tuple[float, int, float, bool]]]]:
        table = []
        for s in range(self.n_states):
            row = []
            for a in range(self.n_actions):
                if self.terminal[s] or self.blocked[s]:
                    # Absorbing: never sampled in an episode, but keeps P complete.
                    row.append([(1.0, s, 0.0, True)])
                    continue
                probs: dict[int, float] = {}
                moves = [(a, 1.0 - self.slip)] + [(p, self.slip / 2) for p in _PERPENDICULAR[a]]
                for move, prob in moves:
                    if prob > 0:
                        nxt = self._move(s, move)
                        probs[nxt] = probs.get(nxt, 0.0) + prob
                row.append([self._outcome(p, n) for n, p in probs.items()])
            table.append(row)
        return table

    def _outcome(self, prob: float, cell: int) -> tuple[float, int, float, bool]:
        """Entering ``cell``: its reward; a cliff cell sends the agent back to the start."""
        reward = float(self.cell_reward[cell])
        if self.cliff[cell]:
            return prob, self.start_state, reward, False
        return prob, cell, reward, bool(self.terminal[cell])

    def __str__(self) -> str:
        return self.render_text(self._state)

    def __repr__(self) -> str:
        return (
            f"GridWorld({self.name!r}, {self.n_cols}x{self.n_rows}, "
            f"step_reward={self.step_reward}, "
            f"slip={self.slip}, terminals={self.terminal_rewards})"
        )


def check_world(env: object) -> TabularWorld:
    """``env`` if it is a tdlib world; ``ValueError`` naming what it got otherwise."""
    if not isinstance(env, TabularWorld):
        raise ValueError(
            "env must be a tdlib world (tdlib.worlds.cleaning_robot(), random_walk(), "
            "cliff_walking(), maximization_bias() or a GridWorld; for a Gymnasium environment, "
            f"tdlib.worlds.from_gymnasium(env)), got {env!r}"
        )
    return env


@register_jitable(inline="always")
def sample_transition(
    world: Outcomes, state: int, action: int, rng: np.random.Generator
) -> tuple[int, float, bool]:
    """Sample the outcome of ``(state, action)``: one uniform draw inverted through the
    cumulative probabilities, and one normal draw only where the reward is random.

    Plain numpy and scalars, so numba compiles it; compiled and uncompiled calls draw the
    same numbers.

    Args:
        world: the world's ``Outcomes``.
        state, action: where the agent is and what it does.
        rng: the generator.

    Returns:
        ``(next_state, reward, terminated)``.
    """
    u = rng.random()
    k = world.prob.shape[2]
    cumulative = 0.0
    for i in range(k):
        cumulative += world.prob[state, action, i]
        if u < cumulative or i == k - 1:
            reward = world.reward[state, action, i]
            if world.noisy and world.reward_sd[state, action, i] > 0.0:
                reward += world.reward_sd[state, action, i] * rng.standard_normal()
            return world.next_state[state, action, i], reward, world.terminated[state, action, i]
    return world.next_state[state, action, 0], world.reward[state, action, 0], True  # k == 0


@register_jitable(inline="always")
def uniform_index(n: int, rng: np.random.Generator) -> int:
    """An integer drawn uniformly from ``[0, n)`` with one ``rng.random()`` draw.

    ``floor(u * n)``: compiled, it allocates nothing (numba's ``rng.integers`` builds a
    one-element array per call), and compiled and uncompiled calls draw the same number.
    """
    return min(int(rng.random() * n), n - 1)


@register_jitable
def exploring_start(candidates: np.ndarray, rng: np.random.Generator) -> int:
    """A start state drawn uniformly from ``candidates`` (``env.start_candidates(...)``);
    one draw from ``rng``, none when there is a single candidate (a fixed start)."""
    if candidates.shape[0] == 1:
        return candidates[0]
    return candidates[uniform_index(candidates.shape[0], rng)]


def _check_map(
    grid: Sequence[str], terminal_rewards: Mapping[str, float], cliffs: Mapping[str, float]
) -> tuple[str, ...]:
    if isinstance(grid, str) or not len(grid):
        raise ValueError(f"grid must be a non-empty list of strings, one per row, got {grid!r}")
    rows = tuple(str(row) for row in grid)
    allowed = {MAP_FREE, MAP_START, MAP_OBSTACLE, *terminal_rewards, *cliffs}
    for name, keys in (("terminal_rewards", terminal_rewards), ("cliffs", cliffs)):
        for key in keys:
            if len(key) != 1 or key in {MAP_FREE, MAP_START, MAP_OBSTACLE}:
                raise ValueError(
                    f"{name} keys must be single characters other than '.', 'S', '#', got {key!r}"
                )
    if set(terminal_rewards) & set(cliffs):
        raise ValueError(
            f"a character cannot be both terminal and cliff: {set(terminal_rewards) & set(cliffs)}"
        )
    if len({len(r) for r in rows}) != 1 or not rows[0]:
        raise ValueError(
            f"grid rows must be non-empty and of equal length, got lengths {[len(r) for r in rows]}"
        )
    bad = sorted({c for r in rows for c in r} - allowed)
    if bad:
        raise ValueError(f"grid has unknown characters {bad!r}; allowed are {sorted(allowed)!r}")
    starts = sum(r.count(MAP_START) for r in rows)
    if starts != 1:
        raise ValueError(f"grid must contain exactly one start 'S', found {starts}")
    if not any(c in terminal_rewards for r in rows for c in r):
        raise ValueError("grid must contain at least one terminal cell")
    return rows


CLEANING_ROBOT_MAP = ("...+", ".#.-", "S...")


def cleaning_robot(*, step_reward: float = -0.04, slip: float = 0.2) -> GridWorld:
    """The post's 4x3 cleaning-robot world (Russell & Norvig's 4x3 world).

    Charging station ``+1`` at (4, 3), stairs ``-1`` at (4, 2), obstacle at (2, 2), start at
    (1, 1); the commanded move with 0.8, each perpendicular move with 0.1; -0.04 for
    entering any non-terminal cell. ``step_reward=0`` gives the zero-reward world of the
    post's TD(lambda) section.
    """
    return GridWorld(CLEANING_ROBOT_MAP, step_reward=step_reward, slip=slip, name="cleaning robot")


def random_walk(
    n_states: int = 5, left_reward: float = 0.0, right_reward: float = 1.0
) -> GridWorld:
    """Sutton & Barto's random walk (2018, Example 6.2 with 5 states; Example 7.1 with 19).

    A row of ``n_states`` non-terminal cells between two terminals; the walk starts in the
    middle cell, and the policy that defines it moves LEFT or RIGHT with probability 1/2
    (``tdlib.policies.random_policy(env, (LEFT, RIGHT))``). Entering the left end pays
    ``left_reward``, the right end ``right_reward``, every other step 0; no slipping.
    In the post's coordinates the walk lies on y = 1, its terminals at x = 1 and
    x = n_states + 2.

    With the defaults (5 states, 0 and +1, gamma = 1) the true values of A..E are
    1/6 .. 5/6; with 19 states and -1 / +1 they rise linearly from -0.9 to 0.9.
    """
    if isinstance(n_states, bool) or not isinstance(n_states, (int, np.integer)) or n_states < 1:
        raise ValueError(f"n_states must be an integer >= 1, got {n_states!r}")
    middle = (n_states - 1) // 2
    row = "-" + "." * middle + "S" + "." * (n_states - 1 - middle) + "+"
    return GridWorld(
        [row],
        step_reward=0.0,
        slip=0.0,
        terminal_rewards={"-": left_reward, "+": right_reward},
        name=f"{n_states}-state random walk",
    )


CLIFF_MAP = ("............", "............", "............", "SCCCCCCCCCCG")


def cliff_walking() -> GridWorld:
    """Sutton & Barto's cliff walking (2018, Example 6.6): a 12 x 4 grid, start at the
    bottom left (1, 1), goal at the bottom right (12, 1), the cliff between them.

    Every step costs -1 (entering the goal too); stepping into the cliff costs -100 and
    puts the agent back on the start without ending the episode; no slipping. With
    gamma = 1 the best path runs along the edge of the cliff (13 steps, return -13).
    """
    return GridWorld(
        CLIFF_MAP,
        step_reward=-1.0,
        slip=0.0,
        terminal_rewards={"G": -1.0},
        cliffs={"C": -100.0},
        name="cliff walking",
    )


def maximization_bias(n_actions: int = 10, mean: float = -0.1, sd: float = 1.0) -> TabularWorld:
    """Sutton & Barto's maximization-bias world (2018, Example 6.7, Figure 6.5).

    Description:
        Episodes start in A, which has two actions: ``RIGHT_OF_A`` ends the episode with
        reward 0; ``LEFT_OF_A`` moves to B with reward 0. B has ``n_actions`` actions,
        each ending the episode with a reward drawn from Normal(``mean``, ``sd``). With
        ``mean < 0`` going left is worse, yet Q-learning's max over B's noisy estimates
        makes it look better at first.

    Actions:
        A: ``LEFT_OF_A = 0``, ``RIGHT_OF_A = 1``; B: ``0 .. n_actions - 1``, all ending
        the episode. ``env.n_actions_at`` gives each state's count.

    Observations:
        ``0`` the left end (terminal), ``1`` B, ``2`` A, ``3`` the right end (terminal),
        laid out as in the book's figure; ``env.state_names`` names them.

    Rewards:
        0, except B's actions: Normal(``mean``, ``sd``).

    Episode end:
        On reaching either end: an episode lasts 1 step (right) or 2 (left).

    Arguments:
        n_actions: B's number of actions, >= 1.
        mean, sd: the normal distribution of B's rewards (sd >= 0).
    """
    n_actions = check_positive_int("n_actions", n_actions)
    mean = check_in_range("mean", mean, -1e6, 1e6)
    sd = check_in_range("sd", sd, 0.0, 1e6)
    return MaximizationBias(n_actions, mean, sd)


LEFT_OF_A, RIGHT_OF_A = 0, 1


class MaximizationBias(TabularWorld):
    """The world of ``maximization_bias``; build it with that function."""

    LEFT_END, B, A, RIGHT_END = 0, 1, 2, 3
    state_names = ("left end", "B", "A", "right end")

    def __init__(self, n_actions: int, mean: float, sd: float) -> None:
        self.name = "maximization bias"
        self.mean, self.sd = mean, sd
        self.n_states, self.n_actions = 4, max(2, n_actions)
        self.terminal = np.array([True, False, False, True])
        self.start_state = self.A
        self.P = [
            [[(1.0, self.LEFT_END, 0.0, True)] for _ in range(self.n_actions)],
            [[(1.0, self.LEFT_END, mean, True)] for _ in range(n_actions)],
            [[(1.0, self.B, 0.0, False)], [(1.0, self.RIGHT_END, 0.0, True)]],
            [[(1.0, self.RIGHT_END, 0.0, True)] for _ in range(self.n_actions)],
        ]
        reward_sd = np.zeros((self.n_states, self.n_actions))
        reward_sd[self.B, :n_actions] = sd
        self._tabulate_outcomes(reward_sd)
        self._state: int | None = None
        self._elapsed = 0

    def render_text(self, state: int | None) -> str:
        where = "no episode" if state is None else self.state_names[state]
        return f"maximization bias: {where}"

    def __repr__(self) -> str:
        return (
            f"maximization_bias(n_actions={int(self.n_actions_at[self.B])}, "
            f"mean={self.mean}, sd={self.sd})"
        )


# ------------------------------------------------------------------ Gymnasium, both ways
GYMNASIUM_IDS: dict[str, Callable[..., TabularWorld]] = {
    "tdlib/CleaningRobot-v0": cleaning_robot,
    "tdlib/CliffWalking-v0": cliff_walking,
    "tdlib/RandomWalk-v0": random_walk,
    "tdlib/MaximizationBias-v0": maximization_bias,
}


def _made(factory: Callable[..., TabularWorld], render_mode: str | None = None, **kwargs):
    """What ``gymnasium.make`` calls: the world from ``factory(**kwargs)``, rendering as
    ``render_mode`` asks, and taking every action of its action space in every state
    (``TabularWorld.step``)."""
    if render_mode not in (None, *TabularWorld.metadata["render_modes"]):
        raise ValueError(
            f"render_mode must be one of {TabularWorld.metadata['render_modes']} or None, "
            f"got {render_mode!r}"
        )
    world = factory(**kwargs)
    world.render_mode = render_mode
    world.stay_on_missing_actions = bool((world.n_actions_at < world.n_actions).any())
    return world


def register_gymnasium() -> None:
    """Register the course's worlds with Gymnasium (``import tdlib`` does it), so that
    ``gymnasium.make("tdlib/CleaningRobot-v0")`` builds ``cleaning_robot()``; keyword
    arguments go to the factory (``gymnasium.make("tdlib/RandomWalk-v0", n_states=19)``)."""
    for env_id, factory in GYMNASIUM_IDS.items():
        if env_id not in gymnasium.registry:
            gymnasium.register(env_id, entry_point=functools.partial(_made, factory))


# Gymnasium's toy-text grids: how to draw them (the map's characters) and which way each
# of their actions points, as (dx, dy) in the post's coordinates (y up).
_GYMNASIUM_GRIDS = {
    "FrozenLakeEnv": (("LEFT", "DOWN", "RIGHT", "UP"), ((-1, 0), (0, -1), (1, 0), (0, 1))),
    "CliffWalkingEnv": (ACTION_NAMES, ACTION_XY),
}
_ARROW_OF_XY = dict(zip(ACTION_XY, ACTION_ARROWS, strict=True))
# Wrappers that leave the dynamics as unwrapped.P describes them.
_TRANSPARENT_WRAPPERS = ("TimeLimit", "OrderEnforcing", "PassiveEnvChecker")


def from_gymnasium(env: gymnasium.Env, *, name: str | None = None) -> GymnasiumWorld:
    """A tdlib world with the dynamics of a Gymnasium environment, for ``run``, ``dp``, the
    plots and the widgets.

    The environment needs ``Discrete`` observation and action spaces and a transition
    table ``env.unwrapped.P`` (``P[s][a] = [(prob, next_state, reward, terminated), ...]``,
    as Gymnasium's toy-text environments have), and its first state must be uniform over
    ``unwrapped.initial_state_distrib`` where it has one. States entered by a terminating
    transition are the world's terminals. Actions keep Gymnasium's numbers, so a policy
    learned on the world runs unchanged in the environment. FrozenLake and CliffWalking
    come out as grids (``to_cell``, drawn as grids); others, like Taxi, as numbered states.

    Args:
        env: e.g. ``gymnasium.make("FrozenLake-v1")``; wrappers other than Gymnasium's
            ``TimeLimit``, ``OrderEnforcing`` and ``PassiveEnvChecker`` are refused, since
            ``P`` describes the environment without them.
        name: the world's name (default: the environment's id).

    Raises:
        ValueError: naming what is missing: a discrete space, the P table, a uniform start,
            or a termination that depends on more than the state entered.
    """
    wrapper = env
    while isinstance(wrapper, gymnasium.Wrapper):
        if type(wrapper).__name__ not in _TRANSPARENT_WRAPPERS:
            raise ValueError(
                f"env is wrapped in {type(wrapper).__name__}, which may change what "
                "env.unwrapped.P describes; pass the environment without it"
            )
        wrapper = wrapper.env
    base = env.unwrapped
    for what, space in (("observation", env.observation_space), ("action", env.action_space)):
        if not isinstance(space, spaces.Discrete) or space.start != 0:
            raise ValueError(f"env's {what} space must be Discrete(n) from 0, got {space!r}")
    P = getattr(base, "P", None)
    if P is None:
        raise ValueError(
            f"env ({type(base).__name__}) has no transition table env.unwrapped.P "
            "(P[s][a] = [(prob, next_state, reward, terminated), ...]): from_gymnasium reads "
            "the dynamics from it, and Gymnasium's toy-text environments have one"
        )
    spec_id = env.spec.id if env.spec is not None else type(base).__name__
    steps = env.spec.max_episode_steps if env.spec is not None else None
    kind = GymnasiumGrid if type(base).__name__ in _GYMNASIUM_GRIDS else GymnasiumWorld
    return kind(base, P, name=name or spec_id, max_steps=steps or 1000)


class GymnasiumWorld(TabularWorld):
    """A world whose table comes from a Gymnasium environment; build it with
    ``from_gymnasium``.

    Attributes:
        starts: the states an episode may start in (uniformly), shape ``(n_starts,)``.
        reachable: mask of the states an episode can be in or end in; the others are
            ``blocked`` (never a start, not drawn).
        source: the Gymnasium environment (unwrapped) it was built from.
    """

    @property
    def blocked(self) -> np.ndarray:
        """Mask of the states no episode reaches."""
        return ~self.reachable

    def __init__(self, base: gymnasium.Env, P: Mapping, *, name: str, max_steps: int) -> None:
        self.name, self.source, self.max_steps = name, base, int(max_steps)
        self.n_states, self.n_actions = int(base.observation_space.n), int(base.action_space.n)
        self.P = [
            [
                [(float(p), int(n), float(r), bool(t)) for p, n, r, t in P[s][a]]
                for a in range(self.n_actions)
            ]
            for s in range(self.n_states)
        ]
        self.starts = self._starts(base)
        self.start_state = int(self.starts[0])
        self.terminal, self.reachable = self._terminals()
        self._tabulate_outcomes()
        self._state: int | None = None
        self._elapsed = 0

    def _terminals(self) -> tuple[np.ndarray, np.ndarray]:
        """(terminal, reachable) masks: the states an episode from ``starts`` can be in, and
        those of them entered by a terminating transition. What follows a terminal (the
        table's rows for it, such as FrozenLake's self-loops) and what no episode reaches
        (Taxi's delivered passengers away from the taxi, CliffWalking's cliff) is ignored.

        Raises:
            ValueError: if a terminal is also entered without termination.
        """
        terminal = np.zeros(self.n_states, dtype=bool)
        reachable = np.zeros(self.n_states, dtype=bool)
        reachable[self.starts] = True
        frontier = list(self.starts)
        while frontier:
            s = frontier.pop()
            for outs in self.P[s]:
                for p, n, _, t in outs:
                    if p > 0 and t:
                        terminal[n] = True
                    elif p > 0 and not reachable[n]:
                        reachable[n] = True
                        frontier.append(n)
        both = np.flatnonzero(terminal & reachable)
        if both.size:
            raise ValueError(
                f"state {int(both[0])} is entered both with terminated=True and without: "
                "tdlib's terminals are states, so the termination must depend on the state "
                "entered only"
            )
        return terminal, reachable | terminal

    def _starts(self, base: gymnasium.Env) -> np.ndarray:
        isd = getattr(base, "initial_state_distrib", None)
        if isd is None:
            return np.array([int(base.reset(seed=0)[0])], dtype=np.int64)
        isd = np.asarray(isd, dtype=float)
        support = np.flatnonzero(isd > 0)
        if not np.allclose(isd[support], 1.0 / support.size):
            raise ValueError("env's initial_state_distrib must be uniform over its states")
        return support.astype(np.int64)

    def start_candidates(self, exploring_starts: bool) -> np.ndarray:
        """All non-terminal states with exploring starts, else the environment's starts."""
        return self.nonterminal_states if exploring_starts else self.starts

    def __repr__(self) -> str:
        return f"from_gymnasium({self.name!r}: {self.n_states} states, {self.n_actions} actions)"


class GymnasiumGrid(GridCoordinates, GymnasiumWorld):
    """A grid from Gymnasium (FrozenLake, CliffWalking); build it with ``from_gymnasium``.

    Cells and pictures as in ``GridWorld``: ``grid`` is the environment's map (FrozenLake's
    ``S F H G``; for CliffWalking ``S``, ``.``, ``C`` for the cliff, ``G``), ``cliff`` marks
    the cells the agent is never in, and the actions keep Gymnasium's order
    (``action_names``).
    """

    def __init__(self, base: gymnasium.Env, P: Mapping, *, name: str, max_steps: int) -> None:
        super().__init__(base, P, name=name, max_steps=max_steps)
        self.action_names, self.action_xy = _GYMNASIUM_GRIDS[type(base).__name__]
        self.action_arrows = tuple(_ARROW_OF_XY[xy] for xy in self.action_xy)
        self.cliff = ~self.reachable  # CliffWalking's cliff: stepping in sends you back
        if hasattr(base, "desc"):
            self.grid = tuple(bytes(row).decode() for row in base.desc)
        else:
            rows, cols = base.shape
            chars = np.where(self.cliff.reshape(rows, cols), "C", ".")
            chars.flat[self.start_state] = "S"
            chars.flat[np.flatnonzero(self.terminal)] = "G"
            self.grid = tuple("".join(row) for row in chars)
        self.n_rows, self.n_cols = len(self.grid), len(self.grid[0])
        self.obstacle = np.zeros(self.n_states, dtype=bool)
        self.cell_reward = np.array([self._reward_into(s) for s in range(self.n_states)])

    def _reward_into(self, state: int) -> float:
        """The reward of the transitions into ``state`` (0 if none reaches it)."""
        rewards = [r for row in self.P for outs in row for p, n, r, _ in outs if n == state]
        return float(rewards[0]) if rewards else 0.0
