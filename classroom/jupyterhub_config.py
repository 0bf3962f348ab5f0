# JupyterHub's configuration for a class on one server: `make classroom` starts it.
#
# Each learner is a real Linux user of this server; their JupyterLab runs as them, in
# their own home, from the classroom's environment (.venv-classroom: the course plus
# nbgrader and JupyterHub), with the course copied into ~/course before each start by
# classroom/deliver.py (a notebook the learner changed is never overwritten). The hub
# listens on 127.0.0.1 only: put a TLS-terminating proxy (nginx, Caddy) in front of it
# for a class, or use The Littlest JupyterHub, which does that and this setup for you.
#
# Logging in: PAM (the learners' Linux passwords) unless CLASSROOM_AUTH says otherwise;
# the tests set CLASSROOM_AUTH=dummy (any password in CLASSROOM_PASSWORD). For a real
# class use your school's login (oauthenticator: Google, GitHub, GitLab, Azure AD,
# generic OAuth) or NativeAuthenticator (learners sign up, you approve); see the README.
import os
import pwd
import sys
from pathlib import Path

c = get_config()  # noqa: F821 - JupyterHub's config loader defines get_config

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
from deliver import deliver  # noqa: E402

STATE = Path(os.environ.get("CLASSROOM_STATE", HERE / "state"))
STATE.mkdir(parents=True, exist_ok=True)
ENVIRONMENT = Path(sys.executable).parent  # the hub runs from the classroom's environment

c.JupyterHub.ip = "127.0.0.1"
c.JupyterHub.port = int(os.environ.get("CLASSROOM_PORT", "8000"))
c.JupyterHub.hub_ip = "127.0.0.1"
c.JupyterHub.hub_port = int(os.environ.get("CLASSROOM_HUB_PORT", "8081"))
c.ConfigurableHTTPProxy.command = [str(HERE / "node_modules" / ".bin" / "configurable-http-proxy")]
c.ConfigurableHTTPProxy.api_url = (
    f"http://127.0.0.1:{int(os.environ.get('CLASSROOM_PROXY_PORT', '8001'))}"
)
c.JupyterHub.db_url = f"sqlite:///{STATE / 'jupyterhub.sqlite'}"
c.JupyterHub.cookie_secret_file = str(STATE / "jupyterhub_cookie_secret")
c.JupyterHub.pid_file = str(STATE / "jupyterhub.pid")

learners = [name for name in os.environ.get("CLASSROOM_LEARNERS", "").split(",") if name]
teacher = os.environ.get("CLASSROOM_TEACHER", "")
c.Authenticator.allowed_users = set(learners) | ({teacher} if teacher else set())
c.Authenticator.admin_users = {teacher} if teacher else set()
if os.environ.get("CLASSROOM_AUTH") == "dummy":
    c.JupyterHub.authenticator_class = "dummy"
    c.DummyAuthenticator.password = os.environ["CLASSROOM_PASSWORD"]

# A service token with the rights a teacher's scripts need (the load test uses it).
if os.environ.get("CLASSROOM_API_TOKEN"):
    c.JupyterHub.services = [
        {"name": "teacher-tools", "api_token": os.environ["CLASSROOM_API_TOKEN"]}
    ]
    c.JupyterHub.load_roles = [
        {
            "name": "teacher-tools",
            "scopes": ["admin:users", "admin:servers", "tokens", "access:servers"],
            "services": ["teacher-tools"],
        }
    ]

c.Spawner.cmd = [str(ENVIRONMENT / "jupyterhub-singleuser")]
c.Spawner.default_url = "/lab/tree/course/00_gridworld.ipynb"
c.Spawner.notebook_dir = "~"
c.Spawner.http_timeout = 120
c.Spawner.start_timeout = 120
c.Spawner.environment = {"PATH": f"{ENVIRONMENT}:/usr/local/bin:/usr/bin:/bin"}
if os.environ.get("TDLIB_PRECOMPILED"):
    c.Spawner.environment["TDLIB_PRECOMPILED"] = os.environ["TDLIB_PRECOMPILED"]


COURSE = Path(os.environ.get("CLASSROOM_COURSE", HERE.parent / "notebooks"))


def deliver_course(spawner):
    """Copy the course (CLASSROOM_COURSE, default the repository's notebooks/) into the
    learner's home before their server starts."""
    user = pwd.getpwnam(spawner.user.name)
    deliver(Path(user.pw_dir), COURSE, owner=(user.pw_uid, user.pw_gid))


c.Spawner.pre_spawn_hook = deliver_course
