"""The course's JupyterHub for a class of local users, on 127.0.0.1.

    python classroom/hub.py start N      (make classroom N=30)
    python classroom/hub.py remove N

``start`` makes the Linux users learner1 .. learnerN (and a teacher, ``teacher``) where
they do not exist yet, each with a random password (in ``classroom/state/passwords.txt``,
readable by root only), and runs the hub in the foreground until Ctrl-C: learners log in
at http://127.0.0.1:8000/ with PAM, their Linux password. It needs root: the hub starts
each learner's server as that learner. ``remove`` deletes the users and their homes.
"""

from __future__ import annotations

import os
import secrets
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

HERE = Path(__file__).resolve().parent
ENVIRONMENT = HERE.parent / ".venv-classroom" / "bin"


def learner_names(n: int, prefix: str = "learner") -> list[str]:
    return [f"{prefix}{i}" for i in range(1, n + 1)]


def create_users(names: list[str]) -> dict[str, str]:
    """Make each of ``names`` a Linux user with a home and a new random password (users
    that exist keep their home and get a new password); return name -> password."""
    passwords = {}
    for name in names:
        if subprocess.run(["id", name], capture_output=True).returncode != 0:
            subprocess.run(["useradd", "--create-home", "--shell", "/bin/bash", name], check=True)
        passwords[name] = secrets.token_urlsafe(12)
    lines = "".join(f"{name}:{password}\n" for name, password in passwords.items())
    subprocess.run(["chpasswd"], input=lines, text=True, check=True)
    return passwords


def remove_users(names: list[str]) -> None:
    for name in names:
        subprocess.run(["pkill", "-u", name], capture_output=True)
        subprocess.run(["userdel", "--remove", name], capture_output=True)


def start_hub(
    learners: list[str],
    *,
    state: Path,
    port: int = 8000,
    teacher: str = "",
    auth: str = "pam",
    password: str = "",
    api_token: str = "",
    log: Path | None = None,
    extra_env: dict[str, str] | None = None,
) -> subprocess.Popen:
    """Start JupyterHub (``classroom/jupyterhub_config.py``) and wait until it answers."""
    state.mkdir(parents=True, exist_ok=True)
    env = {
        **os.environ,
        "PATH": f"{ENVIRONMENT}{os.pathsep}{os.environ.get('PATH', '')}",
        "CLASSROOM_STATE": str(state),
        "CLASSROOM_PORT": str(port),
        "CLASSROOM_HUB_PORT": str(port + 81),
        "CLASSROOM_PROXY_PORT": str(port + 1),
        "CLASSROOM_LEARNERS": ",".join(learners),
        "CLASSROOM_TEACHER": teacher,
        "CLASSROOM_AUTH": auth,
        "CLASSROOM_PASSWORD": password,
        "CLASSROOM_API_TOKEN": api_token,
        **(extra_env or {}),
    }
    out = open(log, "w") if log else None  # noqa: SIM115 - the hub writes to it while it runs
    hub = subprocess.Popen(
        [str(ENVIRONMENT / "jupyterhub"), "-f", str(HERE / "jupyterhub_config.py")],
        cwd=state,
        env=env,
        stdout=out,
        stderr=subprocess.STDOUT if out else None,
    )
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        if hub.poll() is not None:
            raise RuntimeError(f"JupyterHub exited with {hub.returncode}; see {log}")
        try:
            urllib.request.urlopen(f"http://127.0.0.1:{port}/hub/api/", timeout=2)
            return hub
        except OSError:
            time.sleep(0.5)
    hub.terminate()
    raise RuntimeError(f"JupyterHub did not answer on port {port} within 60 s; see {log}")


def main(argv: list[str]) -> None:
    command, n = argv[0], int(argv[1])
    names = learner_names(n)
    if command == "remove":
        remove_users([*names, "teacher"])
        return
    passwords = create_users([*names, "teacher"])
    state = HERE / "state"
    state.mkdir(exist_ok=True)
    secret = state / "passwords.txt"
    secret.write_text("".join(f"{k} {v}\n" for k, v in passwords.items()))
    secret.chmod(0o600)
    hub = start_hub(names, state=state, teacher="teacher")
    print(
        f"JupyterHub for {n} learners at http://127.0.0.1:8000/ (passwords: {secret}); "
        "Ctrl-C stops it"
    )
    try:
        hub.wait()
    except KeyboardInterrupt:
        hub.terminate()
        hub.wait()


if __name__ == "__main__":
    main(sys.argv[1:])
