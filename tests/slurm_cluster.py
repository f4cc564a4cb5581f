"""A throw-away single-node SLURM cluster (Debian's slurm-wlm) for the workflow test.

Everything lives in one directory: munged with its own socket, slurmctld and
slurmd with a generated ``slurm.conf`` (no accounting; finished jobs stay
visible to ``squeue`` for an hour, which is what the executor plugin's
``squeue`` status command needs). Needs root (slurmd runs jobs as the
submitting user) and the binaries ``munged``, ``slurmctld``, ``slurmd``,
``sinfo``; :func:`available` says whether they are there.
"""

from __future__ import annotations

import os
import shutil
import socket
import subprocess
import time
from contextlib import contextmanager
from pathlib import Path

BINARIES = ("munged", "slurmctld", "slurmd", "sinfo", "sbatch", "squeue")
MUNGE_KEY = Path("/etc/munge/munge.key")
# srun inside a batch job reads the compiled-in path (SLURM_CONF is not passed on),
# so the generated file is linked there for the cluster's lifetime
SYSTEM_CONF = Path("/etc/slurm/slurm.conf")


def available() -> str | None:
    """None if a cluster can be started here, else the reason it cannot."""
    missing = [b for b in BINARIES if shutil.which(b) is None]
    if missing:
        return f"not installed: {', '.join(missing)} (apt-get install slurm-wlm)"
    if os.geteuid() != 0:
        return "needs root (slurmd)"
    if not MUNGE_KEY.is_file():
        return f"no munge key at {MUNGE_KEY}"
    if SYSTEM_CONF.exists() or SYSTEM_CONF.is_symlink():
        return f"{SYSTEM_CONF} exists (a real cluster's configuration is not touched)"
    return None


def _conf(root: Path, host: str, cpus: int, memory_mb: int) -> str:
    return f"""\
ClusterName=filsimtest
SlurmctldHost={host}
SlurmUser=root
SlurmdUser=root
StateSaveLocation={root}/state
SlurmdSpoolDir={root}/spool
SlurmctldPidFile={root}/slurmctld.pid
SlurmdPidFile={root}/slurmd.pid
SlurmctldPort=16817
SlurmdPort=16818
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket={root}/munge.socket
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
MinJobAge=3600
ReturnToService=2
SlurmctldLogFile={root}/slurmctld.log
SlurmdLogFile={root}/slurmd.log
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
NodeName={host} CPUs={cpus} RealMemory={memory_mb} State=UNKNOWN
PartitionName=debug Nodes=ALL Default=YES MaxTime=INFINITE State=UP
"""


@contextmanager
def single_node_cluster(root: Path, memory_mb: int = 8000):
    """Start munged, slurmctld and slurmd under ``root``; yield the environment to use.

    The environment has ``SLURM_CONF`` set; the daemons are stopped on exit.
    """
    root = Path(root)
    for sub in ("state", "spool"):
        (root / sub).mkdir(parents=True, exist_ok=True)
    host = socket.gethostname().split(".")[0]
    conf = root / "slurm.conf"
    conf.write_text(_conf(root, host, os.cpu_count() or 1, memory_mb))
    env = dict(os.environ, SLURM_CONF=str(conf))
    procs = []
    SYSTEM_CONF.parent.mkdir(parents=True, exist_ok=True)
    SYSTEM_CONF.symlink_to(conf)
    try:
        subprocess.run(
            [
                "munged",
                "--force",
                f"--socket={root}/munge.socket",
                f"--key-file={MUNGE_KEY}",
                f"--pid-file={root}/munged.pid",
                f"--log-file={root}/munged.log",
                f"--seed-file={root}/munged.seed",
            ],
            check=True,
            env=env,
        )
        for daemon in ("slurmctld", "slurmd"):
            procs.append(subprocess.Popen([daemon, "-D", "-f", str(conf)], env=env))
        deadline = time.monotonic() + 60
        while True:
            out = subprocess.run(
                ["sinfo", "-h", "-o", "%t"], env=env, capture_output=True, text=True
            ).stdout.strip()
            if out == "idle":
                break
            if time.monotonic() > deadline:
                raise RuntimeError(f"the node did not come up (sinfo: {out!r}); see {root}")
            time.sleep(0.5)
        yield env
    finally:
        for proc in procs:
            proc.terminate()
        for proc in procs:
            try:
                proc.wait(timeout=20)
            except subprocess.TimeoutExpired:
                proc.kill()
        SYSTEM_CONF.unlink(missing_ok=True)
        pid_file = root / "munged.pid"
        if pid_file.is_file():
            try:
                os.kill(int(pid_file.read_text().strip()), 15)
            except (ProcessLookupError, ValueError):
                pass
