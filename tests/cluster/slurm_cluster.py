"""A one-node Slurm cluster on this machine for the campaign tests: munged with a key of its own,
slurmctld and slurmd with a minimal slurm.conf, all in a temporary folder, ports on 127.0.0.1,
run as the current user, no cgroups. Use it as a context manager: the daemons are stopped on the
way out, whatever happened.

    with SlurmCluster() as cluster:
        subprocess.run(["sbatch", ...], env=cluster.env)
"""
import os
import shutil
import socket
import subprocess
import tempfile
import time

DAEMONS = ("munged", "mungekey", "slurmctld", "slurmd", "sbatch", "squeue", "sinfo", "scancel")


def missing_programs():
    """The programs of the cluster that are not installed (Debian: slurm-wlm, munge)."""
    return [p for p in DAEMONS if shutil.which(p) is None and
            not os.path.exists(os.path.join("/usr/sbin", p))]


def _program(name):
    return shutil.which(name) or os.path.join("/usr/sbin", name)


def _free_port():
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class SlurmCluster:
    def __init__(self, cpus=2, start_timeout_s=60):
        self.cpus = cpus
        self.start_timeout_s = start_timeout_s
        self.dir = None
        self.env = None
        self.node = socket.gethostname()
        self._processes = []

    # ---------------------------------------------------------------- lifecycle
    def __enter__(self):
        # Executable for all: munged refuses a socket folder the clients cannot reach.
        self.dir = tempfile.mkdtemp(prefix="evb_slurm_")
        os.chmod(self.dir, 0o755)
        try:
            self._start()
        except BaseException:
            self.stop()
            raise
        return self

    def __exit__(self, *exc):
        self.stop()
        return False

    def path(self, name):
        return os.path.join(self.dir, name)

    def _start(self):
        for sub in ("state", "spool"):
            os.makedirs(self.path(sub))
        key = self.path("munge.key")
        subprocess.run([_program("mungekey"), "--create", "--keyfile", key], check=True,
                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        os.chmod(key, 0o600)
        socket_path = self.path("munge.socket")
        self._spawn("munged", [_program("munged"), "--foreground", "--force",
                               f"--socket={socket_path}", f"--key-file={key}",
                               f"--log-file={self.path('munged.log')}",
                               f"--pid-file={self.path('munged.pid')}",
                               f"--seed-file={self.path('munged.seed')}"])
        self._wait_for(lambda: os.path.exists(socket_path), "munged's socket")

        conf = self.path("slurm.conf")
        user = subprocess.run(["id", "-un"], check=True, capture_output=True,
                              text=True).stdout.strip()
        with open(conf, "w") as f:
            f.write(f"""# A one-node test cluster (tests/cluster/slurm_cluster.py)
ClusterName=evbsort-test
SlurmctldHost={self.node}(127.0.0.1)
SlurmctldPort={_free_port()}
SlurmdPort={_free_port()}
SlurmUser={user}
SlurmdUser={user}
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket={socket_path}
StateSaveLocation={self.path('state')}
SlurmdSpoolDir={self.path('spool')}
SlurmctldPidFile={self.path('slurmctld.pid')}
SlurmdPidFile={self.path('slurmd.pid')}
SlurmctldLogFile={self.path('slurmctld.log')}
SlurmdLogFile={self.path('slurmd.log')}
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/builtin
MpiDefault=none
ReturnToService=2
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
SwitchType=switch/none
# Ended jobs stay visible to squeue for 10 minutes (there is no accounting for sacct).
MinJobAge=600
SlurmdParameters=config_overrides
NodeName={self.node} NodeAddr=127.0.0.1 CPUs={self.cpus} State=UNKNOWN
PartitionName=test Nodes={self.node} Default=YES MaxTime=INFINITE State=UP
""")
        self.env = dict(os.environ, SLURM_CONF=conf)
        self._spawn("slurmctld", [_program("slurmctld"), "-D", "-i", "-f", conf])
        self._wait_for(lambda: self._quiet(["scontrol", "ping"]) and
                       "UP" in self._output(["scontrol", "ping"]), "slurmctld")
        self._spawn("slurmd", [_program("slurmd"), "-D", "-f", conf, "-N", self.node])
        self._wait_for(lambda: self._output(["sinfo", "-h", "-N", "-o", "%T"]).strip() == "idle",
                       "the node to be idle in sinfo")

    def stop(self):
        # Newest first: slurmd, slurmctld, munged; each one we started, by its own pid.
        for name, process in reversed(self._processes):
            if process.poll() is None:
                process.terminate()
                try:
                    process.wait(timeout=15)
                except subprocess.TimeoutExpired:
                    process.kill()
                    process.wait()
        self._processes = []
        if self.dir is not None:
            if os.environ.get("EVB_KEEP_CLUSTER_DIR"):
                print(f"cluster folder kept: {self.dir}")
            else:
                shutil.rmtree(self.dir, ignore_errors=True)
            self.dir = None

    # ---------------------------------------------------------------- helpers
    def _spawn(self, name, argv):
        log = open(self.path(f"{name}.out"), "w")
        process = subprocess.Popen(argv, stdout=log, stderr=subprocess.STDOUT,
                                   env=self.env or os.environ, start_new_session=True)
        self._processes.append((name, process))

    def _wait_for(self, ready, what):
        deadline = time.monotonic() + self.start_timeout_s
        while time.monotonic() < deadline:
            for name, process in self._processes:
                if process.poll() is not None:
                    raise RuntimeError(f"{name} exited ({process.returncode}) waiting for {what}:"
                                       f"\n{self.log(name)}")
            if ready():
                return
            time.sleep(0.25)
        raise RuntimeError(f"timed out waiting for {what}:\n" +
                           "\n".join(self.log(n) for n, _ in self._processes))

    def log(self, name):
        text = ""
        for file in (f"{name}.out", f"{name}.log"):
            try:
                with open(self.path(file)) as f:
                    text += f"--- {file}\n" + f.read()[-3000:]
            except OSError:
                pass
        return text

    def _quiet(self, argv):
        return subprocess.run(argv, env=self.env, stdout=subprocess.DEVNULL,
                              stderr=subprocess.DEVNULL).returncode == 0

    def _output(self, argv):
        return subprocess.run(argv, env=self.env, capture_output=True, text=True).stdout

    def job_states(self, job_id):
        """{array index: state} of a job array, as squeue shows it (ended jobs included)."""
        out = self._output(["squeue", "-h", "-r", "--states=all", "-j", str(job_id), "-o",
                            "%i|%T"])
        states = {}
        for line in out.splitlines():
            element, _, state = line.partition("|")
            if "_" in element:
                index = element.split("_", 1)[1]
                if index.isdigit():
                    states[int(index)] = state.strip()
            else:
                states[None] = state.strip()
        return states
