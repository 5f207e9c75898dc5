#!/usr/bin/python3
"""Attacks on a running `otql serve` (loopback only, bounded in count and time), for
tests/serve/serve_attacks.sh. Prints one line per attack: name, the status it got, what it
measured; exits 1 if any attack got another answer than the contract says.
Usage: attacks.py HOST:PORT SERVER_PID
"""
import os
import sys
import threading
import time

sys.path.insert(0, __file__.rsplit("/tests/", 1)[0] + "/clients/python")
import grpc  # noqa: E402
from otql_client import load_stubs  # noqa: E402

pb, pb_grpc = load_stubs()
addr, pid = sys.argv[1], int(sys.argv[2])
failures = 0


def proc(key):
    for line in open(f"/proc/{pid}/status"):
        if line.startswith(key + ":"):
            return int(line.split()[1])
    return -1


def report(name, ok, what):
    global failures
    failures += not ok
    print(f"{'ok' if ok else 'FAIL'}: {name}: {what}")


channel = grpc.insecure_channel(addr, options=[("grpc.max_send_message_length", 64 << 20)])
stub = pb_grpc.PolicyStub(channel)
spec = stub.GetSpec(pb.SpecRequest(), timeout=10)
sd, ad, H = spec.state_dim, spec.action_dim, spec.horizon


def status_of(call):
    try:
        call()
        return "OK", ""
    except grpc.RpcError as e:
        return e.code().name, e.details()


def episode(action_value=0.0, steps=3):
    ep = pb.Episode()
    for t in range(steps):
        s = ep.steps.add()
        s.state.extend([0.1 * t] * sd)
        s.action.extend([action_value if t == 1 else 0.0] + [0.0] * (ad - 1))
    ep.final_state.extend([0.0] * sd)
    return ep


# 1. Raw (motor) units in SendEpisode: INVALID_ARGUMENT naming the field and step, not RESOURCE_EXHAUSTED.
code, msg = status_of(lambda: stub.SendEpisode(episode(1.7), timeout=10))
report("action outside [-1, 1] in SendEpisode", code == "INVALID_ARGUMENT" and msg.startswith("steps[1].action[0]"),
       f"{code}: {msg[:90]}")
code, msg = status_of(lambda: stub.SendEpisode(episode(float("nan")), timeout=10))
report("NaN action in SendEpisode", code == "INVALID_ARGUMENT" and "steps[1].action[0]" in msg, f"{code}: {msg[:70]}")
# 2. A huge message: refused by the size limit.
req = pb.ActRequest()
req.state.extend([0.0] * (5 << 20))
code, msg = status_of(lambda: stub.Act(req, timeout=10))
report("20 MiB request", code == "RESOURCE_EXHAUSTED", f"{code}: {msg[:60]}")
# 3. A long instruction to a state policy, a wrong width: INVALID_ARGUMENT.
code, msg = status_of(lambda: stub.Act(pb.ActRequest(state=[0.0] * (sd + 1)), timeout=10))
report("wrong state width", code == "INVALID_ARGUMENT" and msg.startswith("state:"), f"{code}: {msg[:60]}")

# 3b. Bytes that are not an ActRequest (a client built from another .proto): gRPC's own INTERNAL
# with an empty message; 2000 of them, then the server still answers.
raw = channel.unary_unary("/otql.serve.v1.Policy/Act", request_serializer=lambda x: x, response_deserializer=lambda x: x)
codes = set()
for k in range(2000):
    try:
        raw(bytes([0xFF, 0xFF, k % 256, 0x0A, 0x05]), timeout=10)
        codes.add("OK")
    except grpc.RpcError as e:
        codes.add(e.code().name)
report("2000 malformed messages", codes == {"INTERNAL"}, f"{sorted(codes)}")
# 3c. A token server: missing and wrong tokens are UNAUTHENTICATED (TOKEN_ADDR set by the caller).
if os.environ.get("TOKEN_ADDR"):
    tstub = pb_grpc.PolicyStub(grpc.insecure_channel(os.environ["TOKEN_ADDR"]))
    got = []
    for md in ([], [("authorization", "Bearer wrong")], [("authorization", "wrong")]):
        try:
            tstub.GetSpec(pb.SpecRequest(), metadata=md, timeout=10)
            got.append("OK")
        except grpc.RpcError as e:
            got.append(e.code().name)
    report("no token, a wrong token, a malformed header", got == ["UNAUTHENTICATED"] * 3, f"{got}")

# 4. A client that never reads: it sends 20 000 requests on one stream; the server stops reading
# it after serve.max_inflight_per_stream, so its memory stays flat.
rss0, threads0 = proc("VmRSS"), proc("Threads")
sent = [0]
stop = threading.Event()


def requests():
    while not stop.is_set() and sent[0] < 20000:
        sent[0] += 1
        yield pb.ActRequest(state=[0.0] * sd, request_id=sent[0])


call = stub.StreamAct(requests(), timeout=30)  # never iterated: the answers are not read
time.sleep(6)
rss1 = proc("VmRSS")
stop.set()
call.cancel()
time.sleep(1)
report("a StreamAct client that never reads", rss1 - rss0 < 40 << 10,
       f"{sent[0]} requests generated, server RSS {rss0 >> 10} -> {rss1 >> 10} MiB")

# 5. A flood of streams: beyond serve.max_streams they are refused; threads stay bounded.
N = 100
calls, codes = [], {}


def gen(ev):
    yield pb.ActRequest(state=[0.0] * sd)
    ev.wait(10)


events = [threading.Event() for _ in range(N)]
flood = [stub.StreamAct(gen(events[i]), timeout=20) for i in range(N)]
outcomes = []


def drain(c):
    try:
        for _ in c:
            pass
        outcomes.append("OK")
    except grpc.RpcError as e:
        outcomes.append(e.code().name)


readers = [threading.Thread(target=drain, args=(c,)) for c in flood]
for r in readers:
    r.start()
time.sleep(4)
threads_peak, rss_peak = proc("Threads"), proc("VmRSS")
for e in events:
    e.set()
for r in readers:
    r.join(30)
refused = outcomes.count("RESOURCE_EXHAUSTED")
report(f"{N} concurrent streams (serve.max_streams {os.environ.get('MAX_STREAMS', '?')})",
       refused >= N - int(os.environ.get("MAX_STREAMS", "64")) and threads_peak < 400,
       f"{refused} refused RESOURCE_EXHAUSTED, {outcomes.count('OK')} served; server threads {threads0} -> peak "
       f"{threads_peak}, RSS peak {rss_peak >> 10} MiB")

# 6. A flood of connections, each one Act: all answered, threads bounded.
def one_conn(out):
    ch = grpc.insecure_channel(addr, options=[("grpc.use_local_subchannel_pool", 1)])
    st = pb_grpc.PolicyStub(ch)
    try:
        st.Act(pb.ActRequest(state=[0.0] * sd), timeout=30)
        out.append("OK")
    except grpc.RpcError as e:
        out.append(e.code().name)
    ch.close()


res = []
ts = [threading.Thread(target=one_conn, args=(res,)) for _ in range(200)]
for t in ts:
    t.start()
for t in ts:
    t.join(60)
report("200 connections at once, one Act each", res.count("OK") == 200,
       f"{res.count('OK')} OK; server threads now {proc('Threads')}, RSS {proc('VmRSS') >> 10} MiB")
# The server still answers after all of it.
code, _ = status_of(lambda: stub.Act(pb.ActRequest(state=[0.0] * sd), timeout=10))
report("Act after the attacks", code == "OK", code)
sys.exit(1 if failures else 0)
