#!/usr/bin/python3
"""The ROS link against real ROS (issue 23, docs/ros.md): every case starts a private roscore on a
free loopback port (ROS_MASTER_URI=http://127.0.0.1:PORT, ROS_IP=127.0.0.1, ROS_HOME in a temporary
directory), runs revreplay's ROS commands against it and stops everything it started, by pid.
    usage: ros_test.py CASE REVREPLAY_BINARY SOURCE_DIR
CASE: identity | realtime | lost | wrongtype | bag | rospy | topics"""
import json, os, re, shutil, signal, socket, subprocess, sys, tempfile, time, xmlrpc.client

CASE, BIN, SRC = sys.argv[1], os.path.abspath(sys.argv[2]), os.path.abspath(sys.argv[3])
TMP = tempfile.mkdtemp(prefix="revreplay_ros_")
PROCS = []


def fail(msg):
    print("FAIL:", msg)
    sys.exit(1)


def free_port():
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    p = s.getsockname()[1]
    s.close()
    return p


PORT = free_port()
ENV = dict(os.environ, ROS_MASTER_URI="http://127.0.0.1:%d" % PORT, ROS_IP="127.0.0.1", ROS_HOME=os.path.join(TMP, "home"),
           MIRO_ROBOT_NAME="miro", PYTHONUNBUFFERED="1")
ENV.pop("ROS_HOSTNAME", None)


def start(args, name, **kw):
    log = open(os.path.join(TMP, name + ".log"), "w")
    p = subprocess.Popen(args, env=ENV, stdout=log, stderr=subprocess.STDOUT, cwd=TMP, start_new_session=True, **kw)
    PROCS.append(p)
    return p


def stop(p, sig=signal.SIGINT, wait=10):
    if p.poll() is None:
        try:
            os.killpg(p.pid, sig)
        except ProcessLookupError:
            pass
        try:
            p.wait(wait)
        except subprocess.TimeoutExpired:
            os.killpg(p.pid, signal.SIGKILL)
            p.wait()


def cleanup():
    for p in reversed(PROCS):
        stop(p, wait=5)
    if os.environ.get("KEEP") is None:
        shutil.rmtree(TMP, ignore_errors=True)
    else:
        print("kept", TMP)


def roscore():
    start(["roscore", "-p", str(PORT)], "roscore")
    master = xmlrpc.client.ServerProxy(ENV["ROS_MASTER_URI"])
    t0 = time.time()
    while time.time() - t0 < 30:
        try:
            master.getSystemState("/test")
            return master
        except OSError:
            time.sleep(0.1)
    fail("roscore did not start on port %d" % PORT)


def wait_for(pred, what, timeout=20):
    t0 = time.time()
    while time.time() - t0 < timeout:
        if pred():
            return
        time.sleep(0.05)
    fail("timed out waiting for " + what)


def has_service(master, name):
    return any(s[0] == name for s in master.getSystemState("/test")[2][2])


def robot(master, *args):
    p = start([BIN, "ros-robot"] + list(args), "robot_%d" % len(PROCS))
    wait_for(lambda: has_service(master, "/miro/sim/reset") or p.poll() is not None, "ros-robot")
    if p.poll() is not None:
        fail("ros-robot exited: " + open(os.path.join(TMP, "robot_%d.log" % (len(PROCS) - 1))).read())
    return p


def run(args, timeout=600, check=True):
    t0 = time.time()
    r = subprocess.run(args, env=ENV, cwd=TMP, capture_output=True, text=True, timeout=timeout)
    if check and r.returncode != 0:
        fail("%s exited %d:\n%s%s" % (" ".join(args), r.returncode, r.stdout, r.stderr))
    return r, time.time() - t0


FAST = ["--body", "kinematic", "--integrator", "euler"]


def case_identity():
    """ros-run against ros-robot --clock lockstep = run, byte for byte (trials.csv), both engines."""
    master = roscore()
    for name, engine in (("fast", FAST), ("default", [])):
        body = ["--body", "kinematic"] if engine else []
        r = robot(master, "--clock", "lockstep", *body)
        common = ["--experiments", "2", "--trials", "3", "--seed", "7", "--replay", "on", "--set", "trial.timeout=40", "--quiet"] + engine
        _, t_run = run([BIN, "run", "--out", "run_" + name, "--threads", "1"] + common)
        _, t_ros = run([BIN, "ros-run", "--out", "ros_" + name] + common)
        a = open(os.path.join(TMP, "run_" + name, "trials.csv"), "rb").read()
        b = open(os.path.join(TMP, "ros_" + name, "trials.csv"), "rb").read()
        if a != b:
            fail("%s engine: trials.csv of ros-run differs from run's:\n%s\n%s" % (name, a.decode(), b.decode()))
        if a.count(b"\n") != 7:
            fail("%s engine: expected 6 trials, got\n%s" % (name, a.decode()))
        m = json.load(open(os.path.join(TMP, "ros_" + name, "manifest.json")))
        ros = m["run"]["ros"]
        if m["command"] != "ros-run" or ros["mode"] != "lockstep" or m["run"]["interrupted"]:
            fail("%s engine: manifest %s" % (name, m["run"]))
        print("%s engine: identical; lockstep %.1fx real time (%d round trips, %.0f us each), run %.2f s, ros-run %.2f s" %
              (name, m["run"]["real_time_factor_per_thread"], ros["round_trips"], 1e6 * ros["mean_round_trip_s"], t_run, t_ros))
        stop(r)


def case_realtime():
    """One fast-engine trial in real time reaches the goal; the control period's jitter is in the manifest."""
    master = roscore()
    robot(master, "--clock", "realtime", "--body", "kinematic")
    start = ["--set", "start.first_x=0", "--set", "start.first_y=0.3", "--set", "start.first_theta=1.5707963267948966"]
    _, t = run([BIN, "ros-run", "--mode", "realtime", "--out", "rt", "--experiments", "1", "--trials", "1", "--seed", "3",
                "--quiet"] + FAST + start, timeout=120)
    rows = open(os.path.join(TMP, "rt", "trials.csv")).read().splitlines()
    if len(rows) != 2 or rows[1].split(",")[3] != "0":
        fail("the real-time trial did not reach the goal: %s" % rows)
    j = json.load(open(os.path.join(TMP, "rt", "manifest.json")))["run"]["ros"]["jitter"]
    if j["periods"] < 50 or not (j["max_late_s"] >= j["p99_late_s"] >= 0):
        fail("jitter not measured: %s" % j)
    print("real time: goal after %s s; jitter over %d periods: mean %.2g s, rms %.2g s, p99 %.2g s, max %.2g s (wall %.1f s)" %
          (rows[1].split(",")[2], j["periods"], j["mean_late_s"], j["rms_late_s"], j["p99_late_s"], j["max_late_s"], t))


def case_lost():
    """The robot killed mid-run: ros-run exits non-zero within the time-out, the finished trials kept."""
    master = roscore()
    r = robot(master, "--clock", "lockstep", "--body", "kinematic")
    p = start([BIN, "ros-run", "--out", "lost", "--experiments", "1", "--trials", "100", "--seed", "7", "--robot-timeout", "2",
               "--quiet"] + FAST, "rosrun")
    time.sleep(4)
    if p.poll() is not None:
        fail("ros-run ended before the robot was killed")
    r.send_signal(signal.SIGKILL)
    r.wait()
    t0 = time.time()
    try:
        code = p.wait(15)
    except subprocess.TimeoutExpired:
        fail("ros-run still runs 15 s after the robot died (--robot-timeout 2)")
    took = time.time() - t0
    out = open(os.path.join(TMP, "rosrun.log")).read()
    if code == 0 or "/miro/lockstep/state" not in out or took > 2 + 5:
        fail("exit %d after %.1f s:\n%s" % (code, took, out))
    rows = open(os.path.join(TMP, "lost", "trials.csv")).read().splitlines()[1:]
    m = json.load(open(os.path.join(TMP, "lost", "manifest.json")))
    if not rows or len(rows) >= 100 or not m["run"]["interrupted"] or "failure" not in m["run"]["ros"]:
        fail("finished trials not kept: %d rows, manifest %s" % (len(rows), m["run"]))
    print("robot lost: exit %d %.1f s after the kill, %d finished trials kept; %s" % (code, took, len(rows), out.strip().splitlines()[-1]))


def case_wrongtype():
    """A publisher of the wrong type on the pose topic: an error naming the topic and both types."""
    roscore()
    start(["rostopic", "pub", "-r", "10", "/miro/sensors/body_pose", "std_msgs/String", "data: wrong"], "pub")
    master = xmlrpc.client.ServerProxy(ENV["ROS_MASTER_URI"])
    wait_for(lambda: any(t[0] == "/miro/sensors/body_pose" for t in master.getTopicTypes("/test")[2]), "the wrong publisher")
    r, t = run([BIN, "ros-run", "--mode", "realtime", "--out", "wrong", "--experiments", "1", "--trials", "1", "--quiet"] + FAST,
               timeout=60, check=False)
    msg = r.stderr
    if r.returncode != 2 or not all(s in msg for s in ("/miro/sensors/body_pose", "std_msgs/String", "geometry_msgs/Pose2D")):
        fail("exit %d, message: %s" % (r.returncode, msg))
    if os.path.exists(os.path.join(TMP, "wrong")):
        fail("the output directory was created")
    print("wrong type: exit 2 in %.1f s: %s" % (t, msg.strip()))


def case_bag():
    """A bag recorded from a lockstep run, replayed with trace --bag, equals trace of the same trajectory as CSV."""
    master = roscore()
    robot(master, "--clock", "lockstep", "--body", "kinematic")
    rec = start(["rosbag", "record", "-O", "run.bag", "/miro/sensors/body_pose", "/miro/sensors/odom", "/miro/reward_value",
                 "/clock"], "record")
    wait_for(lambda: any(s[0] == "/miro/sensors/body_pose" and len(s[1]) >= 1 for s in master.getSystemState("/test")[2][1]),
             "rosbag record's subscription")
    time.sleep(1)
    run([BIN, "ros-run", "--out", "bagrun", "--experiments", "1", "--trials", "2", "--seed", "7", "--quiet"] + FAST)
    time.sleep(1)
    stop(rec)
    bag = os.path.join(TMP, "run.bag")
    wait_for(lambda: os.path.exists(bag), "run.bag")
    # The same trajectory as CSV, by docs/ros.md's rule, read with rosbag's Python API: odometry
    # (stamped with the simulated time) and the body pose (at the bag's times, which rosbag record
    # takes from /clock: poses recorded at one tick share its time and only the first is kept).
    import math
    import rosbag
    b = rosbag.Bag(bag)
    rewards = [(t.to_nsec(), 1 if m.data else 0) for _, m, t in b.read_messages(topics=["/miro/reward_value"])]
    for topic in ("/miro/sensors/odom", "/miro/sensors/body_pose"):
        rows, ns0, last, k, reward = [], None, -1.0, 0, 0
        for _, msg, t in b.read_messages(topics=[topic]):
            if topic.endswith("odom"):
                q = msg.pose.pose.orientation
                x, y = msg.pose.pose.position.x, msg.pose.pose.position.y
                th = math.atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z))
                ns = msg.header.stamp.to_nsec()
            else:
                x, y, th = msg.x, msg.y, (msg.theta + 2 * 3.141592653589793 if msg.theta < 0 else msg.theta)
                ns = t.to_nsec()
            while k < len(rewards) and rewards[k][0] <= t.to_nsec():
                reward = rewards[k][1]
                k += 1
            ns0 = ns if ns0 is None else ns0
            tt = float(ns - ns0) * 1e-9
            if tt <= last:
                continue
            last = tt
            rows.append("%r,%r,%r,%r,%d" % (tt, x, y, th, reward))
        if len(rows) < (100 if topic.endswith("odom") else 2):
            fail("the bag holds only %d poses on %s" % (len(rows), topic))
        name = topic.split("/")[-1]
        open(os.path.join(TMP, name + ".csv"), "w").write("t,x,y,theta,reward\n" + "\n".join(rows) + "\n")
        common = ["--integrator", "euler", "--seed", "4", "--sample-dt", "0.1"]
        run([BIN, "trace", "--bag", bag, "--pose-topic", topic, "--reward-topic", "/miro/reward_value", "--out", "tbag_" + name] + common)
        run([BIN, "trace", "--trajectory", name + ".csv", "--out", "tcsv_" + name] + common)
        files = sorted(f for f in os.listdir(os.path.join(TMP, "tcsv_" + name)) if f.endswith(".csv"))
        for f in files:
            if open(os.path.join(TMP, "tbag_" + name, f), "rb").read() != open(os.path.join(TMP, "tcsv_" + name, f), "rb").read():
                fail("%s: trace --bag and trace of the CSV differ in %s" % (topic, f))
        print("bag, %s: %d poses, %d goal rows; trace --bag equals trace of the CSV in %d files" %
              (topic, len(rows), sum(r.endswith(",1") for r in rows), len(files)))


def case_rospy():
    """experiments/ros/controller.launch: ros-robot in lockstep and a rospy controller written like the
    published node (its topics only) that drives the robot to the goal in simulated time."""
    roscore()
    env = dict(ENV, ROS_PACKAGE_PATH=os.path.join(SRC, "experiments", "ros"), REVREPLAY_BIN=BIN)
    t0 = time.time()
    r = subprocess.run(["roslaunch", "--wait", os.path.join(SRC, "experiments", "ros", "controller.launch"), "clock:=lockstep"],
                       env=env, cwd=TMP, capture_output=True, text=True, timeout=120)
    out = r.stdout + r.stderr
    m = re.search(r"controller: reached the goal at t = ([0-9.]+) s simulated", out)
    if not m:
        fail("the rospy controller did not complete a trial (exit %d):\n%s" % (r.returncode, out[-3000:]))
    print("rospy controller: goal at %s s of simulated time, %.1f s wall (roslaunch)" % (m.group(1), time.time() - t0))


def documented():
    """docs/ros.md's table: (name, type, kind) with /<robot> as /miro."""
    text = open(os.path.join(SRC, "docs", "ros.md")).read()
    block = text.split("<!-- ros interface table -->")[1].split("<!-- end of ros interface table -->")[0]
    out = set()
    for line in block.splitlines():
        cells = [c.strip().strip("`") for c in line.strip().strip("|").split("|")]
        if len(cells) >= 4 and cells[0].startswith("/"):
            out.add((cells[0].replace("<robot>", "miro"), cells[1], cells[2], cells[3]))
    return out


def case_topics():
    """rostopic and rosservice see exactly the documented topics, types and services of ros-robot."""
    master = roscore()
    doc = documented()
    for clock in ("lockstep", "rate", "realtime"):
        r = robot(master, "--clock", clock, "--body", "kinematic")
        time.sleep(0.5)
        lst, _ = run(["rostopic", "list", "-v"], timeout=30)
        seen, section = set(), None
        for line in lst.stdout.splitlines():
            if line.startswith("Published topics"):
                section = "publishes"
            elif line.startswith("Subscribed topics"):
                section = "subscribes"
            m = re.match(r"\s*\* (\S+) \[(\S+)\] (\d+) (publisher|subscriber)", line)
            if m and m.group(1) != "/rosout" and m.group(1) != "/rosout_agg":
                seen.add((m.group(1), m.group(2), section))
        # Only what ros-robot itself publishes or subscribes: roscore's rosout node subscribes /clock
        # too when it started after a robot had set /use_sim_time (a race with roscore's start).
        pubs, subs, _ = master.getSystemState("/test")[2]
        mine = {(t, "publishes") for t, nodes in pubs if "/miro_robot" in nodes} | \
               {(t, "subscribes") for t, nodes in subs if "/miro_robot" in nodes}
        seen = {e for e in seen if (e[0], e[2]) in mine}
        svc, _ = run(["rosservice", "list"], timeout=30)
        for s in svc.stdout.split():
            if s.startswith("/miro/sim/"):
                t, _ = run(["rosservice", "type", s], timeout=30)
                seen.add((s, t.stdout.strip(), "service"))
        want = {(n, t, k) for (n, t, k, modes) in doc if clock in modes or modes == "all"}
        if seen != want:
            fail("--clock %s: rostopic/rosservice see %s, docs/ros.md lists %s (missing %s, extra %s); the master: %s" %
                 (clock, sorted(seen), sorted(want), sorted(want - seen), sorted(seen - want),
                  master.getSystemState("/test")[2]))
        print("--clock %s: %d topics and services, exactly the documented ones" % (clock, len(seen)))
        stop(r)
        wait_for(lambda: not any("/miro_robot" in nodes for kind in master.getSystemState("/test")[2] for _, nodes in kind),
                 "ros-robot to leave the master")


try:
    t0 = time.time()
    globals()["case_" + CASE]()
    print("PASS ros_test %s (%.1f s)" % (CASE, time.time() - t0))
finally:
    cleanup()
