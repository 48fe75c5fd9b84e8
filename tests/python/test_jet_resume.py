#!/usr/bin/env python3
"""granjet-jet --checkpoint-every / --resume: an interrupted and resumed run
writes the same bytes as the uninterrupted one; a bad checkpoint or a
conflicting option is a clear exit 2, never a crash.

usage: test_jet_resume.py PATH/TO/granjet-jet GROUP
GROUP: stick | slip | kill | errors | hostile

stick, slip: the run stopped by --stop-after-steps (deterministically, once
settling and once measuring) and resumed twice, against the same run straight
through: every file byte for byte (results.json apart from its "timing" line,
this process's record); stick writes base64 VTK snapshots, so that the
encoding, a scene option, must come back from the checkpoint. kill: the same
with SIGKILL, twice (the second time
the resumed process), at whatever step the kill lands. errors: missing
directory or checkpoint, truncated and flipped files, conflicting options.
hostile: checkpoints whose CRC is valid (fixed up) but whose experiment
section (gj_impact's: its parameters, the loop's state, its handles) is cut
short or holds out-of-range counts, clocks and indices, or parameters its
handles contradict, and whose user bytes (granjet-jet's session) are not
granjet-jet's."""
import os
import shutil
import json
import signal
import struct
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from gj_pycheck import check, done  # noqa: E402

PROG, GROUP = sys.argv[1], sys.argv[2]
CK = "checkpoint.gjk"


def run(*args, timeout=300):
    return subprocess.run([PROG, "--quiet", *args], capture_output=True, text=True,
                          timeout=timeout)


def files(d):
    return sorted(n for n in os.listdir(d))


def read(path):
    with open(path, "rb") as f:
        return f.read()


def without_timing(data):
    """results.json without its "timing" line (wall time: differs between any two runs)."""
    lines = data.split(b"\n")
    kept = [l for l in lines if not l.startswith(b'  "timing": ')]
    check(len(kept) == len(lines) - 1, "results.json has one timing line")
    return b"\n".join(kept)


def same_outputs(ref, got, what):
    """Every file of ref is in got with the same bytes, and nothing else is."""
    check(files(ref) == files(got), f"{what}: files {files(got)} vs {files(ref)}")
    for name in files(ref):
        if not os.path.exists(os.path.join(got, name)):
            continue
        a, b = read(os.path.join(ref, name)), read(os.path.join(got, name))
        if name == "results.json":
            a, b = without_timing(a), without_timing(b)
        check(a == b, f"{what}: {name} differs")


def timing(d):
    with open(os.path.join(d, "results.json")) as f:
        return json.load(f)["timing"]


def stopped_run(tmp, every, stop):
    """A D_j = 10 run checkpointing every `every` steps, stopped after step
    `stop`: its directory and the checkpoint's bytes."""
    out = os.path.join(tmp, "run")
    p = run("--dj", "10", "--checkpoint-every", str(every), "--stop-after-steps", str(stop),
            "--out", out)
    check(p.returncode == 3, f"setup run: {p.returncode} {p.stderr}")
    return out, read(os.path.join(out, CK))


def reference(tmp, args):
    """The run straight through, written at tmp/run (the path that the
    interrupted runs use too: results.json records --out) and moved to tmp/ref."""
    out = os.path.join(tmp, "run")
    p = run(*args, "--out", out)
    check(p.returncode == 0, f"reference run: {p.returncode} {p.stderr}")
    ref = os.path.join(tmp, "ref")
    os.rename(out, ref)
    return out, ref


# ---- the checkpoint file (doc/reliability.md, "The file format") ----------

CRC_TABLE = []
for i in range(256):
    c = i
    for _ in range(8):
        c = (c >> 1) ^ 0xC96C5795D7870F42 if c & 1 else c >> 1
    CRC_TABLE.append(c)


def crc64(data):
    c = 0xFFFFFFFFFFFFFFFF
    for b in data:
        c = CRC_TABLE[(c ^ b) & 0xFF] ^ (c >> 8)
    return c ^ 0xFFFFFFFFFFFFFFFF


def split_file(data):
    """(header, [(tag, version, name, body)]) of a checkpoint file."""
    n_sec = struct.unpack_from("<Q", data, 24)[0]
    pos, secs = 40, []
    for _ in range(n_sec):
        tag, ver, nl, _res, blen = struct.unpack_from("<IIIIQ", data, pos)
        name = data[pos + 24:pos + 24 + nl]
        secs.append((tag, ver, name, data[pos + 24 + nl:pos + 24 + nl + blen]))
        pos += 24 + nl + blen
    check(pos + 8 == len(data) and crc64(data[:pos]) == struct.unpack_from("<Q", data, pos)[0],
          "checkpoint framing and CRC as documented")
    return data[:40], secs


def join_file(header, secs):
    payload = b"".join(struct.pack("<IIIIQ", t, v, len(n), 0, len(b)) + n + b
                       for t, v, n, b in secs)
    head = header[:16] + struct.pack("<QQ", len(payload), len(secs)) + header[32:40]
    body = head + payload
    return body + struct.pack("<Q", crc64(body))


def with_section(data, tag, body):
    """The checkpoint with the body of the section `tag` replaced (a user
    section's given whole, its length included) and the CRC fixed."""
    header, secs = split_file(data)
    return join_file(header, [(t, v, n, body if t == tag else b) for t, v, n, b in secs])


def section(data, tag):
    return [b for t, _, _, b in split_file(data)[1] if t == tag][0]


def user_bytes(data):
    body = section(data, 10)
    return body[8:8 + struct.unpack_from("<Q", body, 0)[0]]


IMPACT = 11


class Impact:
    """The experiment's section (doc/reliability.md, "The experiment"),
    decoded into named fields and offsets, so that a test can alter one."""

    def __init__(self, raw):
        self.raw, self.pos, self.at, self.value = raw, 0, {}, {}
        n = self.u32("nparams")
        for _ in range(n):
            ln = self.u32(None)
            name = self.take(ln).decode()
            self.f64("param:" + name)
        self.u32("started")
        for name in ("steps", "t", "collisions", "max_end", "max_end_measure", "t_steady",
                     "next_quarter", "q0", "q1", "q2", "q3", "q_n", "q_frames",
                     "next_window", "frames_measured"):
            self.f64(name)
        for name in ("steady", "book_ok", "q_valid", "finished"):
            self.u32(name)
        for name in ("quarter", "win_done", "max_grains", "nwin"):
            self.u64(name)
        self.take(32 * self.value["nwin"])
        self.u64("nprobes")
        self.take(36 * self.value["nprobes"])
        self.handles = {}
        for name in ("grains", "jet", "target", "boundary", "stepper", "probe", "cone", "field",
                     "corr", "bhist"):
            self.u32("version:" + name)
            n = self.u64("length:" + name)
            self.handles[name] = (self.pos, n)
            self.take(n)
        check(self.pos == len(raw), f"the experiment's section used up ({self.pos} of {len(raw)})")

    def take(self, n):
        b = self.raw[self.pos:self.pos + n]
        self.pos += n
        return b

    def _num(self, name, fmt, size):
        v = struct.unpack_from(fmt, self.raw, self.pos)[0]
        if name:
            self.at[name] = (self.pos, fmt)
            self.value[name] = v
        self.pos += size
        return v

    def u32(self, name):
        return self._num(name, "<I", 4)

    def u64(self, name):
        return self._num(name, "<Q", 8)

    def f64(self, name):
        return self._num(name, "<d", 8)

    def patch(self, name, value):
        """The raw bytes with field `name` set to value (in its own format)."""
        b = bytearray(self.raw)
        pos, fmt = self.at[name]
        struct.pack_into(fmt, b, pos, value)
        return bytes(b)


# ---- the groups -------------------------------------------------------------

tmp = tempfile.mkdtemp(prefix="gj-jet-resume-")
try:
    if GROUP in ("stick", "slip"):
        # D_j = 10 diameters (about 4 700 steps, under a second); slip with
        # VTK snapshots too, so that jet.pvd is rebuilt on resume
        if GROUP == "stick":
            # 470 steps: checkpoints inside probe quarters and windows, not at their ends;
            # binary snapshots (not the default), which the resumed parts write without
            # being told
            args = ["--dj", "10", "--vtk-every", "500", "--vtk-encoding", "binary",
                    "--checkpoint-every", "470"]
        else:
            args = ["--dj", "10", "--rule", "slip", "--vtk-every", "400",
                    "--checkpoint-every", "300"]
        out, ref = reference(tmp, args)
        with open(os.path.join(ref, "results.json")) as f:
            summary = json.load(f)
        steps = int(summary["run"]["steps"])
        # Stop once while settling and once while measuring, wherever the
        # engine's bits put the steady state (steps counted from the run).
        # The second stop is half a checkpoint interval before the end, so
        # that its checkpoint falls after the first window of the measurement.
        steady = round(summary["steady_state"]["time"] / summary["parameters"]["dt"])
        every = int(args[args.index("--checkpoint-every") + 1])
        stops = [min(1300, steady // 3), steps - every // 2]
        check(0 < stops[0] < steady < stops[1] < steps,
              f"stops {stops} inside the run (steady at step {steady} of {steps})")
        check(timing(ref)["resumed_from_step"] is None, "a new run is not resumed")
        # checkpointing changes no result: the same run without it
        plain = os.path.join(tmp, "plain")
        plain_args = [a for i, a in enumerate(args)
                      if "--checkpoint-every" not in (a, args[i - 1] if i else "")]
        os.rename(ref, ref + "-k")
        p = run(*plain_args, "--out", out)
        check(p.returncode == 0, f"run without checkpoints: {p.stderr}")
        os.rename(out, plain)
        os.rename(ref + "-k", ref)
        check(CK not in files(plain), "no checkpoint without --checkpoint-every")
        check(files(ref) == sorted(files(plain) + [CK]), "the checkpoint is the only extra file")
        for name in files(plain):
            a, b = read(os.path.join(plain, name)), read(os.path.join(ref, name))
            if name == "results.json":
                a, b = without_timing(a), without_timing(b)
            check(a == b, f"checkpointing changed {name}")
        # stopped, resumed and stopped, resumed to the end
        p = run(*args, "--out", out, "--stop-after-steps", str(stops[0]))
        check(p.returncode == 3 and "stopped after step" in p.stderr and
              "--resume" in p.stderr, f"first part: {p.returncode} {p.stderr!r}")
        check("results.json" not in files(out), "a stopped run writes no results")
        size = os.path.getsize(os.path.join(out, CK))
        u = Impact(section(read(os.path.join(out, CK)), IMPACT))
        every = int(args[args.index("--checkpoint-every") + 1])
        check(u.value["steps"] == stops[0] // every * every,
              f"the checkpoint is at step {u.value['steps']}")
        vtk = args[args.index("--vtk-every") + 1]
        enc = args[args.index("--vtk-encoding") + 1] if "--vtk-encoding" in args else "base64"
        session = user_bytes(read(os.path.join(out, CK))).decode()
        check(session == f"granjet-jet session 1: --vtk-every {vtk} --vtk-encoding {enc} "
                         f"--checkpoint-every {every}", f"the session recorded: {session!r}")
        p = run("--resume", out, "--stop-after-steps", str(stops[1]))
        check(p.returncode == 3, f"second part: {p.returncode} {p.stderr!r}")
        u2 = Impact(section(read(os.path.join(out, CK)), IMPACT))
        check(u2.value["steady"] == 1 and u2.value["win_done"] >= 1,
              f"the second stop is in the measurement: {u2.value['steady']} "
              f"{u2.value['win_done']}")
        t0 = time.monotonic()
        p = run("--resume", out)
        wall = time.monotonic() - t0
        check(p.returncode == 0, f"last part: {p.returncode} {p.stderr!r}")
        check("resumed at step" in p.stdout, "the summary says the run was resumed")
        same_outputs(ref, out, f"{GROUP}: stopped twice and resumed")
        if "--vtk-encoding" in args:
            snaps = [n for n in files(out) if n.endswith(".vtp")]
            raw = [n for n in snaps if b'<AppendedData encoding="raw">' in read(os.path.join(out, n))]
            check(len(snaps) > 5 and raw == snaps,
                  f"every snapshot binary, after the resumes too: {len(raw)} of {len(snaps)}")
        tm = timing(out)
        check(tm["resumed_from_step"] == stops[1] // every * every,
              f"resumed_from_step {tm['resumed_from_step']}")
        print(f"{GROUP}: {steps} steps, checkpoint of {size} bytes at step {u.value['steps']:.0f}, "
              f"last part {wall:.2f} s")

    elif GROUP == "kill":
        # SIGKILL at an unplanned step, twice: in the first process, and in
        # the resumed one after it saved a checkpoint of its own. D_j = 14
        # diameters (about 6 300 steps, some 2.5 s) leaves time for both.
        args = ["--dj", "14", "--checkpoint-every", "250"]
        out, ref = reference(tmp, args)
        ckp = os.path.join(out, CK)

        def start_and_kill(cmd, after_new_checkpoint_of=None, delay=0.3):
            """Starts cmd, waits for a checkpoint (a new file if the inode of
            one is given), waits delay, kills; whether it was killed running."""
            p = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            deadline = time.monotonic() + 120
            while time.monotonic() < deadline and p.poll() is None:
                try:
                    if os.stat(ckp).st_ino != after_new_checkpoint_of:
                        break
                except FileNotFoundError:
                    pass
                time.sleep(0.002)
            time.sleep(delay)
            p.send_signal(signal.SIGKILL)
            return p.wait() == -signal.SIGKILL

        killed = start_and_kill([PROG, "--quiet", *args, "--out", out])
        check(killed, "the first run was killed while running (the scene ran out first?)")
        at1 = Impact(section(read(ckp), IMPACT)).value["steps"]
        # leftovers of a process killed mid-write: removed on resume (a pid
        # that has just exited stands for the dead writer)
        dead = subprocess.Popen(["true"])
        dead.wait()
        stale = [f"{CK}.{dead.pid}-0.tmp", f"results.json.{dead.pid}-3.tmp",
                 f"snapshot_000000.vtp.{dead.pid}-0.tmp"]
        keep = f"notes.{dead.pid}.tmp"  # a user's file that only looks like ours
        for name in stale + [keep]:
            open(os.path.join(out, name), "w").close()
        killed = start_and_kill([PROG, "--quiet", "--resume", out],
                                after_new_checkpoint_of=os.stat(ckp).st_ino, delay=0.1)
        check(killed, "the resumed run was killed while running")
        at2 = Impact(section(read(ckp), IMPACT)).value["steps"]
        check(at2 > at1, f"the resumed run saved checkpoints of its own ({at1} then {at2})")
        check(not [n for n in files(out) if n in stale], "stale temporary files removed")
        check(keep in files(out), "a file not of this program's outputs is left alone")
        os.remove(os.path.join(out, keep))
        # one process per directory: while a resumed run writes it (it has
        # saved a checkpoint of its own), a second resume and a new run there
        # are refused, and the running one is not disturbed
        ino = os.stat(ckp).st_ino
        first = subprocess.Popen([PROG, "--quiet", "--resume", out],
                                 stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and first.poll() is None and os.stat(ckp).st_ino == ino:
            time.sleep(0.002)
        second = run("--resume", out)
        third = run("--dj", "14", "--out", out)
        running = first.poll() is None
        first.send_signal(signal.SIGKILL)
        first.wait()
        check(running, "the first resume was still running while the others tried")
        for what, q in (("a second resume", second), ("a new run", third)):
            check(q.returncode == 2 and "another granjet-jet is writing this directory" in q.stderr,
                  f"{what} into a directory being written: {q.returncode} {q.stderr!r}")
        p = run("--resume", out)
        check(p.returncode == 0, f"resume after the kills: {p.returncode} {p.stderr!r}")
        same_outputs(ref, out, f"killed at steps > {at1:.0f} and > {at2:.0f}, resumed")
        print(f"kill: checkpoints at steps {at1:.0f} and {at2:.0f} when killed")

    elif GROUP == "errors":
        out, good = stopped_run(tmp, 500, 1000)
        before = files(out)

        def refused(args, needle, what):
            p = run(*args)
            check(p.returncode == 2 and needle in p.stderr and p.stdout == "",
                  f"{what}: rc {p.returncode}, stderr {p.stderr!r}")
            return p

        refused(["--resume", os.path.join(tmp, "nowhere")], "cannot use", "missing directory")
        empty = os.path.join(tmp, "empty")
        os.mkdir(empty)
        refused(["--resume", empty], "no checkpoint in", "directory without a checkpoint")
        check(files(empty) == [], "nothing written into it")
        # cut short and flipped: the library refuses, nothing is written
        bad_dir = os.path.join(tmp, "bad")
        os.mkdir(bad_dir)
        variants = [("empty file", b""), ("header only", good[:40]),
                    ("half", good[:len(good) // 2]), ("one byte short", good[:-1]),
                    ("a byte flipped", good[:5000] + bytes([good[5000] ^ 0xFF]) + good[5001:]),
                    ("format version 2", good[:8] + b"\x02" + good[9:])]
        for what, data in variants:
            with open(os.path.join(bad_dir, CK), "wb") as f:
                f.write(data)
            refused(["--resume", bad_dir], "cannot resume from", what)
            check(files(bad_dir) == [CK], f"{what}: nothing written")
        # options with --resume: the scene's must repeat the checkpoint's
        for args, flag in [(["--mu", "0.3"], "--mu"), (["--rule", "slip"], "--rule"),
                           (["--dt", "0.02"], "--dt"), (["--seed", "2"], "--seed"),
                           (["--vtk-every", "100"], "--vtk-every"), (["--dj", "12"], "--dj"),
                           (["--vtk-encoding", "binary"], "--vtk-encoding")]:
            p = refused(["--resume", out, *args], "differs from the checkpoint's", args)
            check(p.stderr.startswith(f"granjet-jet: {flag}:"), f"{args}: names the flag")
        refused(["--resume", out, "--out", empty], "--out", "--out elsewhere")
        check(files(out) == before, "refused resumes wrote nothing")
        # repeating the scene's values, the same --out, and session options are fine
        p = run("--resume", out, "--dj", "10", "--rule", "stick", "--dt", "0.04",
                "--vtk-encoding", "base64",
                "--out", out + "/", "--checkpoint-every", "0", "--stop-after-steps", "1200")
        check(p.returncode == 3, f"same values accepted: {p.returncode} {p.stderr!r}")
        check(read(os.path.join(out, CK)) == good, "--checkpoint-every 0: no new checkpoint")
        # a new run in the directory drops the old checkpoint
        p = run("--dj", "10", "--stop-after-steps", "10", "--out", out)
        check(p.returncode == 3 and CK not in files(out), "a new run removes an old checkpoint")
        h = run("--help")
        for word in ("--checkpoint-every K", "--resume DIR", "--stop-after-steps N",
                     "--vtk-encoding E"):
            check(word in h.stdout, f"--help documents {word}")

    elif GROUP == "hostile":
        # stopped late in the measurement: at 90 % of the run's own length
        # (the engine's bits, not this test, decide when the run ends)
        _, ref = reference(tmp, ["--dj", "10"])
        total = json.load(open(os.path.join(ref, "results.json")))["run"]["steps"]
        shutil.rmtree(ref)
        stop = 400 * int(0.9 * total / 400)
        out, good = stopped_run(tmp, 400, stop)
        u = Impact(section(good, IMPACT))
        check(u.value["steady"] == 1, "the checkpoint is in the measurement")
        d = os.path.join(tmp, "hostile")
        os.mkdir(d)
        ck = os.path.join(d, CK)
        with open(ck, "wb") as f:
            f.write(with_section(good, IMPACT, u.raw))
        p = run("--resume", d, "--stop-after-steps", str(stop + 1))
        check(p.returncode == 3, f"the rewritten file itself resumes: {p.returncode} {p.stderr!r}")

        def refused(body, needle, what, tag=IMPACT):
            with open(ck, "wb") as f:
                f.write(with_section(good, tag, body))
            p = run("--resume", d, "--stop-after-steps", str(stop + 1))
            check(p.returncode == 2 and "cannot resume from" in p.stderr and needle in p.stderr,
                  f"{what}: rc {p.returncode}, stderr {p.stderr!r}")

        raw = u.raw
        # the clock the loop waits for at this checkpoint
        clock, clock_says = (("next_window", "window ends") if u.value["steady"] else
                             ("next_quarter", "probe quarter"))
        cases = [
            (u.patch("param:dj", -1.0), "dj must be in", "dj = -1"),
            (u.patch("param:rule", 7.0), "rule must be a choice index", "rule number 7"),
            (u.patch("param:windows", 1e9), "windows must be in", "10^9 windows"),
            (u.patch("param:dt", float("nan")), "dt must be a number", "dt NaN"),
            (u.patch("param:mu_t", 0.1), "do not go together", "mu_t without rule frictional"),
            (u.patch("param:mu", 0.25), "the stepper's mu is 0.5", "parameters the handles contradict"),
            (u.patch("param:chi", 0.75), "its handles disagree with its parameters",
             "a scene the parameters do not give"),
            (u.patch("started", 2), "0 or 1", "started = 2"),
            (u.patch("param:dj", 1e5), "do not go together", "dj = 1e5: a field grid too large"),
            (u.patch("t", 2.0 ** 52), "a time of", "t = 2^52: a clock a step cannot move"),
            (u.patch("t", u.value["t"] + 1.0), "its stepper at", "a time the stepper's is not"),
            (u.patch("steps", float("inf")), "step count", "steps inf"),
            (u.patch("steps", 123.0), "stepper at", "steps disagree with the stepper"),
            (u.patch("steady", 2), "0 or 1", "steady = 2"),
            (u.patch("finished", 1), "", "finished while the loop waits for a window"),
            (u.patch("quarter", 4), "quarter 4", "quarter 4 of 4"),
            (u.patch("win_done", u.value["nwin"]), "windows done", "every window done"),
            (u.patch("win_done", 1 << 63), "windows done", "win_done 2^63"),
            (u.patch("nwin", 3), "windows for", "3 windows for 4"),
            (u.patch("nwin", 1 << 61), "cannot fit", "2^61 windows"),
            (u.patch("nprobes", 1 << 59), "cannot fit", "2^59 probe windows"),
            (u.patch("version:grains", 99), "the grains has version 99", "a grains section of version 99"),
            (u.patch("length:corr", 1 << 62), "past the end", "a corr section of 2^62 bytes"),
            (u.patch("length:bhist", u.value["length:bhist"] - 1), "", "a bhist section one byte short"),
            (raw + b"\0", "bytes", "a byte too many"),
            # the loop's clocks and sums: a run could not have saved these, and
            # a NaN or far-off quarter end would never close (the run would
            # never end)
            (u.patch(clock, float("nan")), clock_says, f"{clock} NaN"),
            (u.patch(clock, 1e300), clock_says, f"{clock} 1e300"),
            (u.patch(clock, -1.0), clock_says, f"{clock} in the past"),
            (u.patch("q_n", -1.0), "count or sum", "a negative count"),
            (u.patch("frames_measured", float("inf")), "count or sum", "an infinite count"),
        ]
        for body, needle, what in cases:
            refused(body, needle, what)
        # granjet-jet's session: another program's bytes, a foreign option
        for text, what in ((b"abc", "another program's user bytes"),
                           (b"granjet-jet session 1: --vtk-every 1.5", "a session option out of bounds"),
                           (b"granjet-jet session 1: --dj 12", "a scene option in the session")):
            refused(struct.pack("<Q", len(text)) + text, "not granjet-jet's", what, tag=10)
        header, secs = split_file(good)
        with open(ck, "wb") as f:
            f.write(join_file(header, [x for x in secs if x[0] != 10]))
        p = run("--resume", d, "--stop-after-steps", str(stop + 1))
        check(p.returncode == 2 and "not granjet-jet's" in p.stderr, f"no user bytes: {p.stderr!r}")
        # every prefix of the experiment's section (in steps of 7 bytes, which
        # lands at every offset within the 8-byte fields) up to its handles,
        # and a few within them
        cuts = list(range(0, u.handles["grains"][0], 7)) + \
            [u.handles[n][0] + 5 for n in u.handles] + [len(raw) - 1]
        for n in cuts:
            refused(raw[:n], "", f"the experiment's section cut at {n} of {len(raw)}")
        check(files(d) == [CK], f"nothing written by the refused resumes: {files(d)}")
        print(f"hostile: {len(cases) + 3} crafted sections and {len(cuts)} prefixes refused")
    else:
        sys.exit(f"unknown group {GROUP}")
finally:
    shutil.rmtree(tmp, ignore_errors=True)
done()
