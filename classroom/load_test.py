"""A class on the course's hub, measured: ``make classroom-load N=8``.

    python classroom/load_test.py --learners N [--report FILE] [--heavy]

Starts the hub (``classroom/hub.py``) for N local learners (``loadlearner1`` .. made for
the test and removed after it; dummy passwords: this is a test, not a class), then for
all of them at once, as their browsers would and through the hub only (the tdlib in this
process is never imported): starts the learner's server through the hub's REST API,
opens ``course/01_td0_walkthrough.ipynb`` and ``course/08_q_learning.ipynb`` through the
Jupyter server's contents and sessions APIs, runs each top to bottom in its own kernel
over the kernel's websocket, clicks 01's Step button twenty times with the widget comm
messages JupyterLab sends and times each click until the new picture arrives, and runs a
100-run experiment. ``--heavy`` also has learner 1 start a long all-cores experiment
first (SARSA(lambda), 100 runs of 2 000 000 episodes), to measure what it does to the
others' Steps (fair sharing); ``heavy_neighbour`` says whether it was still running when
learner 1 finished the lesson.

Prints, and writes as JSON to ``--report``: the median and 95th percentile of the Step
times, the time to run each notebook, the failed cells (which must be 0), the memory of
each learner's processes, and the CPU the hub and the proxy used.
"""

from __future__ import annotations

import argparse
import asyncio
import json
import os
import secrets
import struct
import subprocess
import sys
import time
import uuid
from pathlib import Path

from tornado.httpclient import AsyncHTTPClient, HTTPRequest
from tornado.websocket import websocket_connect

sys.path.insert(0, str(Path(__file__).resolve().parent))
from hub import create_users, remove_users, start_hub  # noqa: E402

NOTEBOOKS = ("01_td0_walkthrough.ipynb", "08_q_learning.ipynb")
CLICKS = 20
TIMEOUT = 300  # seconds without a message from a kernel before the test gives up
EXPERIMENT = (
    "from tdlib.experiments import run\nfrom tdlib.worlds import cleaning_robot\n"
    "run('q_learning', cleaning_robot(), episodes=2000, runs=100, seed=0, alpha=0.1, "
    "gamma=0.9, epsilon=0.1, exploring_starts=True, progress=False).steps"
)
HEAVY = (
    "from tdlib.experiments import run\nfrom tdlib.worlds import cleaning_robot\n"
    "run('sarsa_lambda', cleaning_robot(), episodes=2_000_000, runs=100, seed=1, alpha=0.01, "
    "gamma=0.99, epsilon=0.1, lam=0.9, progress=False).steps"
)


def percentile(values: list[float], q: float) -> float:
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, int(round(q * (len(ordered) - 1))))]


def decode(frame: str | bytes) -> dict:
    """A kernel message from the server's websocket: JSON text, or the binary frame of a
    message with buffers (a count, offsets, the JSON, the buffers)."""
    if isinstance(frame, str):
        return json.loads(frame)
    (count,) = struct.unpack("!I", frame[:4])
    offsets = struct.unpack(f"!{count}I", frame[4 : 4 + 4 * count])
    end = offsets[1] if count > 1 else len(frame)
    return json.loads(frame[offsets[0] : end])


class Kernel:
    """One notebook's kernel, driven over the Jupyter server's websocket as JupyterLab
    drives it."""

    def __init__(self, socket, session: str) -> None:
        self.socket, self.session = socket, session
        self.widgets: dict[str, dict] = {}  # comm id -> the widget model's state
        # The socket is read all the time, as a browser does: a socket left unread while
        # another notebook runs stops answering the server's pings and is closed.
        self.inbox: asyncio.Queue = asyncio.Queue()
        self.reader = asyncio.ensure_future(self._read())

    async def _read(self) -> None:
        while True:
            frame = await self.socket.read_message()
            await self.inbox.put(frame)
            if frame is None:
                return

    def send(self, msg_type: str, content: dict, channel: str = "shell") -> str:
        msg_id = uuid.uuid4().hex
        header = {
            "msg_id": msg_id,
            "msg_type": msg_type,
            "session": self.session,
            "username": "learner",
            "date": "",
            "version": "5.3",
        }
        message = {"header": header, "parent_header": {}, "metadata": {}, "content": content}
        self.socket.write_message(json.dumps({**message, "channel": channel}))
        return msg_id

    async def receive(self) -> dict:
        frame = await asyncio.wait_for(self.inbox.get(), TIMEOUT)
        if frame is None:
            raise ConnectionError("the kernel's websocket closed")
        msg = decode(frame)
        if msg["msg_type"] == "comm_open":
            self.widgets[msg["content"]["comm_id"]] = msg["content"]["data"].get("state", {})
        return msg

    async def execute(self, code: str) -> tuple[bool, str]:
        """Run ``code``; (ok, error name) once the kernel is idle again."""
        msg_id = self.send(
            "execute_request",
            {
                "code": code,
                "silent": False,
                "store_history": True,
                "user_expressions": {},
                "allow_stdin": False,
                "stop_on_error": False,
            },
        )
        ok, error, idle, replied = True, "", False, False
        while not (idle and replied):
            msg = await self.receive()
            if msg.get("parent_header", {}).get("msg_id") != msg_id:
                continue
            if msg["msg_type"] == "execute_reply":
                replied = True
                ok = msg["content"]["status"] == "ok"
                error = msg["content"].get("ename", "")
            elif msg["msg_type"] == "status" and msg["content"]["execution_state"] == "idle":
                idle = True
        return ok, error

    def find(self, model: str, **state) -> str:
        """The comm id of the first widget of ``model`` whose state has ``state``."""
        for comm_id, shown in self.widgets.items():
            if shown.get("_model_name") == model and all(
                shown.get(k) == v for k, v in state.items()
            ):
                return comm_id
        raise LookupError(f"no {model} with {state} among {len(self.widgets)} widgets")

    async def click(self, button: str, image_ids: set[str]) -> float | None:
        """Click ``button`` as the browser does; seconds until one of ``image_ids`` gets
        its new picture (None if the kernel went idle without drawing one: a Step at the
        end of the episode)."""
        started = time.perf_counter()
        msg_id = self.send(
            "comm_msg",
            {"comm_id": button, "data": {"method": "custom", "content": {"event": "click"}}},
        )
        arrived, idle = None, False
        while not idle:
            msg = await self.receive()
            content = msg.get("content", {})
            picture = ["value"] in content.get("data", {}).get("buffer_paths", [])
            if msg["msg_type"] == "comm_msg" and content.get("comm_id") in image_ids and picture:
                arrived = arrived or time.perf_counter() - started
            if (
                msg["msg_type"] == "status"
                and msg.get("parent_header", {}).get("msg_id") == msg_id
                and content["execution_state"] == "idle"
            ):
                idle = True
        return arrived


class Learner:
    def __init__(self, name: str, base: str, admin_token: str) -> None:
        self.name, self.base, self.admin = name, base, admin_token
        self.http = AsyncHTTPClient()
        self.token = ""

    async def _fetch(self, url: str, token: str, method: str, body: dict | None) -> dict:
        response = await self.http.fetch(
            HTTPRequest(
                url,
                method=method,
                headers={"Authorization": f"token {token}"},
                body=None if method == "GET" else json.dumps(body or {}),
                request_timeout=300,
            )
        )
        return json.loads(response.body) if response.body else {}

    async def hub_api(self, method: str, path: str, body: dict | None = None) -> dict:
        """The hub's REST API, as the teacher's service."""
        return await self._fetch(f"{self.base}/hub/api{path}", self.admin, method, body)

    async def server_api(self, method: str, path: str, body: dict | None = None) -> dict:
        """The learner's own Jupyter server's API, with their token."""
        url = f"{self.base}/user/{self.name}/api{path}"
        return await self._fetch(url, self.token, method, body)

    async def start_server(self) -> float:
        started = time.perf_counter()
        await self.hub_api("POST", f"/users/{self.name}/server")
        while (
            not (await self.hub_api("GET", f"/users/{self.name}"))["servers"]
            .get("", {})
            .get("ready")
        ):
            await asyncio.sleep(0.5)
        self.token = (
            await self.hub_api("POST", f"/users/{self.name}/tokens", {"note": "load test"})
        )["token"]
        return time.perf_counter() - started

    async def open(self, notebook: str) -> tuple[Kernel, list[str]]:
        """A kernel for ``course/notebook`` (a session, as JupyterLab makes) and its code
        cells (none for a notebook that does not exist, such as a scratch one)."""
        path = f"course/{notebook}"
        try:
            content = (await self.server_api("GET", f"/contents/{path}"))["content"]
        except Exception:  # noqa: BLE001 - a scratch notebook: no cells to read
            content = {"cells": []}
        session = await self.server_api(
            "POST", "/sessions", {"path": path, "type": "notebook", "kernel": {"name": "python3"}}
        )
        kernel_id = session["kernel"]["id"]
        url = f"{self.base.replace('http', 'ws')}/user/{self.name}/api/kernels/{kernel_id}/channels"
        socket = await websocket_connect(
            HTTPRequest(url, headers={"Authorization": f"token {self.token}"}),
            max_message_size=256 * 2**20,
        )
        cells = [c["source"] for c in content["cells"] if c["cell_type"] == "code"]
        return Kernel(socket, session["id"]), cells

    async def lesson(self, heavy: bool) -> dict:
        found = {"learner": self.name, "server_start_s": await self.start_server()}
        if heavy:
            kernel, _ = await self.open("scratch-heavy-experiment.ipynb")
            found["heavy"] = asyncio.ensure_future(kernel.execute(HEAVY))
        failed, kernels = [], {}
        for notebook in NOTEBOOKS:
            kernel, cells = await self.open(notebook)
            started = time.perf_counter()
            for index, code in enumerate(cells):
                progress(f"{self.name}: {notebook} cell {index + 1} of {len(cells)}")
                ok, error = await kernel.execute(code)
                if not ok:
                    failed.append(f"{notebook} cell {index}: {error}")
            found[f"{notebook}_s"] = time.perf_counter() - started
            kernels[notebook] = kernel
        first = kernels[NOTEBOOKS[0]]
        step = first.find("ButtonModel", description="Step")
        reset = first.find("ButtonModel", description="Reset")
        images = {k for k, v in first.widgets.items() if v.get("_model_name") == "ImageModel"}
        progress(f"{self.name}: {CLICKS} clicks on Step")
        found["step_s"] = []
        while len(found["step_s"]) < CLICKS:
            took = await first.click(step, images)
            if took is None:  # the episode is over: start it again, as a learner would
                await first.click(reset, images)
            else:
                found["step_s"].append(took)
        progress(f"{self.name}: the 100-run experiment")
        started = time.perf_counter()
        ok, error = await first.execute(EXPERIMENT)
        found["experiment_s"] = time.perf_counter() - started
        if not ok:
            failed.append(f"experiment: {error}")
        found["failed_cells"] = failed
        found["memory_mib"] = memory_mib(self.name)
        if heavy:
            running = found.pop("heavy")
            found["heavy_still_running"] = not running.done()  # it lasted the whole lesson
            running.cancel()
        return found


def progress(text: str) -> None:
    print(text, file=sys.stderr, flush=True)


def memory_mib(user: str) -> float:
    """Resident memory of all of ``user``'s processes (their server and kernels)."""
    out = subprocess.run(["ps", "-u", user, "-o", "rss="], capture_output=True, text=True).stdout
    return sum(int(x) for x in out.split()) / 1024


def cpu_seconds(pid: int) -> float:
    """User and system CPU seconds of ``pid`` and its children so far."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return sum(int(x) for x in fields[11:15]) / os.sysconf("SC_CLK_TCK")


async def class_of(names: list[str], base: str, token: str, heavy: bool) -> list[dict]:
    learners = [Learner(name, base, token) for name in names]
    lessons = (learner.lesson(heavy and i == 0) for i, learner in enumerate(learners))
    return list(await asyncio.gather(*lessons))


def summary(results: list[dict], seconds: float, hub_cpu: float, heavy: bool) -> dict:
    others = results[1:] if heavy else results
    steps = [t for r in others for t in r["step_s"]]
    return {
        "learners": len(results),
        "heavy_neighbour": heavy and results[0].get("heavy_still_running", False),
        "step_median_ms": 1000 * percentile(steps, 0.5),
        "step_p95_ms": 1000 * percentile(steps, 0.95),
        "notebook_s": {nb: max(r[f"{nb}_s"] for r in results) for nb in NOTEBOOKS},
        "experiment_s": max(r["experiment_s"] for r in results),
        "server_start_s": max(r["server_start_s"] for r in results),
        "failed_cells": [f for r in results for f in r["failed_cells"]],
        "memory_mib_per_learner": sum(r["memory_mib"] for r in results) / len(results),
        "hub_and_proxy_cpu_percent": 100 * hub_cpu / seconds,
        "wall_s": seconds,
        "per_learner": results,
    }


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--learners", type=int, default=2)
    parser.add_argument("--report", type=Path)
    parser.add_argument("--heavy", action="store_true")
    parser.add_argument("--port", type=int, default=8100)
    parser.add_argument("--state", type=Path, default=Path("/tmp/tdlib-classroom-load"))
    args = parser.parse_args(argv)
    names = [f"loadlearner{i}" for i in range(1, args.learners + 1)]
    token = secrets.token_hex(16)
    create_users(names)
    hub = start_hub(
        names,
        state=args.state,
        port=args.port,
        auth="dummy",
        password=secrets.token_hex(8),
        api_token=token,
        log=args.state / "hub.log",
    )
    try:
        proxy = int(
            subprocess.run(
                ["pgrep", "-f", f"configurable-http-proxy.*{args.port}"],
                capture_output=True,
                text=True,
            ).stdout.split()[0]
        )
        cpu_before = cpu_seconds(hub.pid) + cpu_seconds(proxy)
        started = time.perf_counter()
        results = asyncio.run(class_of(names, f"http://127.0.0.1:{args.port}", token, args.heavy))
        seconds = time.perf_counter() - started
        report = summary(
            results, seconds, cpu_seconds(hub.pid) + cpu_seconds(proxy) - cpu_before, args.heavy
        )
    finally:
        hub.terminate()
        hub.wait(timeout=60)
        remove_users(names)
    brief = {k: v for k, v in report.items() if k != "per_learner"}
    print(json.dumps(brief, indent=1))
    if args.report:
        args.report.write_text(json.dumps(report, indent=1))
    return report


if __name__ == "__main__":
    main()
