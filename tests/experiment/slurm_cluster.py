#!/usr/bin/python3
"""A real single-node Slurm cluster under a scratch folder, for tests and measurements.

Debian's slurmctld, slurmd and munged, started as root without systemd, with a generated
slurm.conf (nothing under /etc is edited); clients find it through SLURM_CONF. Every daemon
started is stopped on exit (TERM by its recorded pid, KILL after 10 s).

As a program: /usr/bin/python3 tests/experiment/slurm_cluster.py -- COMMAND ...
starts a cluster, runs COMMAND with SLURM_CONF set, stops the cluster and exits with COMMAND's
status (77 when the cluster cannot be started here: not root).
"""

import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time

PACKAGES = ["slurm-wlm", "munge"]
SKIP = 77


class Unavailable(Exception):
    """The cluster cannot run here (not root, packages missing and not installable)."""


def ensure_packages():
    if all(shutil.which(p) for p in ("slurmctld", "slurmd", "munged", "sbatch", "mungekey")):
        return
    if os.geteuid() != 0:
        raise Unavailable("slurm-wlm and munge are not installed and this is not root. Fix: as "
                          "root, apt-get install -y slurm-wlm munge")
    env = dict(os.environ, DEBIAN_FRONTEND="noninteractive")
    subprocess.run(["apt-get", "install", "-y", "-qq", "--no-install-recommends"] + PACKAGES,
                   check=True, env=env, stdout=subprocess.DEVNULL)


class Cluster:
    def __init__(self):
        self.dir = None
        self.procs = []
        self.munged_pid = None
        self.env = None

    def __enter__(self):
        if os.geteuid() != 0:
            raise Unavailable("the Slurm daemons are started as root (SlurmUser=root); this is "
                              f"uid {os.geteuid()}")
        ensure_packages()
        self.dir = tempfile.mkdtemp(prefix="vorbench-slurm-")
        try:
            self._start()
        except BaseException:
            self.__exit__(None, None, None)
            raise
        return self

    def path(self, *parts):
        return os.path.join(self.dir, *parts)

    def _wait(self, what, check, timeout_s=30):
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            if check():
                return
            time.sleep(0.2)
        logs = ""
        for log in ("slurmctld.log", "slurmd.log", "munged.log"):
            if os.path.exists(self.path(log)):
                with open(self.path(log), errors="replace") as f:
                    logs += f"--- {log}\n" + f.read()[-2000:]
        raise RuntimeError(f"Slurm cluster: {what} not reached in {timeout_s} s\n{logs}")

    def _start(self):
        host = socket.gethostname()
        cpus = os.cpu_count() or 1
        os.makedirs(self.path("munge"), mode=0o755)
        for sub in ("state", "spool"):
            os.makedirs(self.path(sub))
        key, sock = self.path("munge", "munge.key"), self.path("munge", "munge.socket.2")
        subprocess.run(["mungekey", "--create", f"--keyfile={key}"], check=True,
                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        os.chmod(key, 0o400)
        subprocess.run(["munged", "--force", f"--key-file={key}", f"--socket={sock}",
                        f"--pid-file={self.path('munged.pid')}",
                        f"--log-file={self.path('munged.log')}",
                        f"--seed-file={self.path('munge', 'munge.seed')}"], check=True)
        with open(self.path("munged.pid")) as f:
            self.munged_pid = int(f.read().split()[0])
        conf = self.path("slurm.conf")
        with open(conf, "w") as f:
            f.write("\n".join([
                "ClusterName=vorbench", f"SlurmctldHost={host}", "SlurmUser=root",
                "SlurmdUser=root", "AuthType=auth/munge", "CredType=cred/munge",
                f"AuthInfo=socket={sock}", f"StateSaveLocation={self.path('state')}",
                f"SlurmdSpoolDir={self.path('spool')}",
                f"SlurmctldPidFile={self.path('slurmctld.own.pid')}",
                f"SlurmdPidFile={self.path('slurmd.own.pid')}",
                f"SlurmctldLogFile={self.path('slurmctld.log')}",
                f"SlurmdLogFile={self.path('slurmd.log')}", "ProctrackType=proctrack/linuxproc",
                "TaskPlugin=task/none", "JobAcctGatherType=jobacct_gather/none",
                "AccountingStorageType=accounting_storage/none", "JobCompType=jobcomp/none",
                "SchedulerType=sched/backfill",
                "SchedulerParameters=batch_sched_delay=0,sched_min_interval=0",
                "MailProg=/bin/true", "SelectType=select/cons_tres", "SelectTypeParameters=CR_Core",
                "MpiDefault=none", "ReturnToService=2", "MinJobAge=300", "KillWait=5",
                f"NodeName={host} CPUs={cpus} Boards=1 SocketsPerBoard=1 CoresPerSocket={cpus} "
                "ThreadsPerCore=1 RealMemory=20000 State=UNKNOWN",
                "PartitionName=debug Nodes=ALL Default=YES MaxTime=INFINITE State=UP", ""]))
        self.env = dict(os.environ, SLURM_CONF=conf)
        munge_ok = subprocess.run(f"munge -n -S {sock} | unmunge -S {sock}", shell=True,
                                  stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        if munge_ok.returncode != 0:
            raise RuntimeError("Slurm cluster: munge does not authenticate")
        for daemon in ("slurmctld", "slurmd"):
            log = open(self.path(daemon + ".out"), "w")
            self.procs.append(subprocess.Popen([daemon, "-D", "-f", conf], env=self.env,
                                               stdout=log, stderr=subprocess.STDOUT,
                                               start_new_session=True))
            if daemon == "slurmctld":
                self._wait("slurmctld UP", lambda: "UP" in self.run(["scontrol", "ping"]).stdout)
        self._wait("an idle node", lambda: self.run(["sinfo", "-h", "-N", "-o", "%t"])
                   .stdout.strip() == "idle")

    def run(self, argv, **kwargs):
        return subprocess.run(argv, env=self.env, capture_output=True, text=True, **kwargs)

    def __exit__(self, *exc):
        # Our daemons only, by the pids recorded when they were started: TERM, then KILL.
        targets = [p.pid for p in reversed(self.procs)]
        if self.munged_pid:
            targets.append(self.munged_pid)
        for pid in targets:
            try:
                os.kill(pid, signal.SIGTERM)
            except ProcessLookupError:
                pass
        deadline = time.monotonic() + 10
        for p in self.procs:
            try:
                p.wait(timeout=max(0.1, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()
        if self.munged_pid:
            while time.monotonic() < deadline and os.path.exists(f"/proc/{self.munged_pid}"):
                time.sleep(0.1)
            try:
                os.kill(self.munged_pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
        if self.dir:
            shutil.rmtree(self.dir, ignore_errors=True)
        return False


def main(argv):
    if "--" not in argv or argv.index("--") == len(argv) - 1:
        print("usage: slurm_cluster.py -- COMMAND ...", file=sys.stderr)
        return 2
    command = argv[argv.index("--") + 1:]
    try:
        with Cluster() as cluster:
            return subprocess.run(command, env=cluster.env).returncode
    except Unavailable as e:
        print(f"slurm_cluster.py: skipped: {e}", file=sys.stderr)
        return SKIP


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
