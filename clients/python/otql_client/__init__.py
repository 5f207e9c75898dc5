"""Python client of `otql serve` (proto/otql_policy.proto), on Debian's python3-grpcio and
python3-protobuf.

    from otql_client import OtqlClient
    c = OtqlClient("127.0.0.1:50051", token=None)
    spec = c.spec()                      # dict: state_dim, action_dim, horizon, cameras, ...
    chunk = c.act(state)                 # np.ndarray [horizon, action_dim], float32
    for chunk in c.stream(states): ...   # StreamAct: one chunk per observation, in order
    c.send_episode(states, actions, final_state, successes=..., rewards=None, demo=False)

The stubs (otql_policy_pb2*.py) are generated from the .proto, never checked in: at build
time into build/clients/python (CMake), or on first import into a cache folder with protoc
and grpc_python_plugin (protobuf-compiler, protobuf-compiler-grpc) when they are not found.
"""
from __future__ import annotations

import hashlib
import os
import pathlib
import time
import subprocess
import sys
import tempfile

import numpy as np

__all__ = ["OtqlClient", "OtqlError", "load_stubs"]

_HERE = pathlib.Path(__file__).resolve().parent
_PROTO = _HERE.parent.parent.parent / "proto" / "otql_policy.proto"


def load_stubs(proto: str | os.PathLike | None = None, out_dir: str | os.PathLike | None = None):
    """Imports otql_policy_pb2 and otql_policy_pb2_grpc: from $OTQL_PY_STUBS or sys.path if they
    are there, else generates them from `proto` (default: the repository's proto/otql_policy.proto)."""
    stub_dir = os.environ.get("OTQL_PY_STUBS")
    if stub_dir and stub_dir not in sys.path:
        sys.path.insert(0, stub_dir)
    try:
        import otql_policy_pb2  # noqa: F401
        import otql_policy_pb2_grpc  # noqa: F401
        return sys.modules["otql_policy_pb2"], sys.modules["otql_policy_pb2_grpc"]
    except ImportError:
        pass
    proto = pathlib.Path(proto or _PROTO)
    if not proto.is_file():
        raise OtqlError(f"{proto}: the .proto to generate the stubs from is missing (set OTQL_PY_STUBS)")
    # The cache is keyed by the .proto's content: stubs of an older proto are never reused.
    digest = hashlib.sha1(proto.read_bytes()).hexdigest()[:12]
    out = pathlib.Path(out_dir or os.path.join(tempfile.gettempdir(), f"otql_py_stubs_{os.getuid()}_{digest}"))
    out.mkdir(parents=True, exist_ok=True)
    plugin = "/usr/bin/grpc_python_plugin"
    cmd = ["protoc", f"-I{proto.parent}", f"--python_out={out}", f"--grpc_out={out}",
           f"--plugin=protoc-gen-grpc={plugin}", str(proto)]
    try:
        subprocess.run(cmd, check=True, capture_output=True, text=True)
    except (OSError, subprocess.CalledProcessError) as e:
        detail = getattr(e, "stderr", "") or str(e)
        raise OtqlError(f"cannot generate the gRPC stubs ({' '.join(cmd)}): {detail}") from e
    sys.path.insert(0, str(out))
    import otql_policy_pb2  # noqa: F401
    import otql_policy_pb2_grpc  # noqa: F401
    return sys.modules["otql_policy_pb2"], sys.modules["otql_policy_pb2_grpc"]


class OtqlError(RuntimeError):
    """A refused call: `code` is the grpc.StatusCode, str() the server's message (field first)."""

    def __init__(self, message, code=None):
        super().__init__(message)
        self.code = code


def _floats(x, name, width=None):
    a = np.asarray(x, dtype=np.float32).reshape(-1)
    if width is not None and a.size != width:
        raise ValueError(f"{name}: {a.size} values, the policy takes {width}")
    return a


class OtqlClient:
    """One connection to an `otql serve` (or `otql train` with rounds.source: external) server."""

    def __init__(self, addr: str, token: str | None = None, tls_ca: str | None = None, timeout: float = 30.0,
                 retry_s: float = 60.0):
        """`timeout`: per call. `retry_s`: how long a call is tried again in all when the server
        answers UNAVAILABLE (no policy yet, restarting) or RESOURCE_EXHAUSTED (full episode store,
        too many streams), with exponential backoff from 0.2 s capped at 10 s; every other error
        (a bad field, a broken policy, a wrong token) is raised at once."""
        import grpc

        self._grpc = grpc
        self.pb, pb_grpc = load_stubs()
        opts = [("grpc.max_receive_message_length", 64 << 20), ("grpc.max_send_message_length", 64 << 20)]
        if tls_ca:
            creds = grpc.ssl_channel_credentials(root_certificates=pathlib.Path(tls_ca).read_bytes())
            self._channel = grpc.secure_channel(addr, creds, options=opts)
        else:
            self._channel = grpc.insecure_channel(addr, options=opts)
        self._stub = pb_grpc.PolicyStub(self._channel)
        self._md = [("authorization", f"Bearer {token}")] if token else []
        self.timeout = timeout
        self.retry_s = retry_s
        self._spec = None

    def close(self):
        self._channel.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def _call(self, fn, msg):
        transient = (self._grpc.StatusCode.UNAVAILABLE, self._grpc.StatusCode.RESOURCE_EXHAUSTED)
        start, wait = time.monotonic(), 0.2
        while True:
            try:
                return fn(msg, metadata=self._md, timeout=self.timeout, wait_for_ready=True)
            except self._grpc.RpcError as e:
                if e.code() not in transient or time.monotonic() - start + wait > self.retry_s:
                    raise OtqlError(f"{e.code().name}: {e.details()}", e.code()) from None
            time.sleep(wait)
            wait = min(10.0, 2 * wait)

    def spec(self) -> dict:
        s = self._call(self._stub.GetSpec, self.pb.SpecRequest())
        self._spec = s
        return {
            "state_dim": s.state_dim, "action_dim": s.action_dim, "horizon": s.horizon,
            "cameras": [{"name": c.name, "height": c.height, "width": c.width, "channels": c.channels,
                         "dtype": c.dtype} for c in s.cameras],
            "takes_instruction": s.takes_instruction, "control_hz": s.control_hz, "task": s.task,
            "agent": s.agent, "policy_version": s.policy_version, "max_batch": s.max_batch,
            "batch_window_ms": s.batch_window_ms, "max_message_bytes": s.max_message_bytes,
            "stored_episodes": s.stored_episodes, "policy_source": s.policy_source,
            "action_low": list(s.action_low), "action_high": list(s.action_high), "rounds": s.rounds,
            "stores_episodes": s.stores_episodes, "max_instruction_bytes": s.max_instruction_bytes,
        }

    @staticmethod
    def _add_images(field, images, where):
        """images: one uint8 [height, width, channels] array per camera of spec() (or (camera, array))."""
        for k, im in enumerate(images or []):
            if isinstance(im, tuple):
                camera, im = im
            else:
                camera = ""
            im = np.asarray(im)
            if im.dtype != np.uint8 or im.ndim != 3:
                raise ValueError(f"{where}[{k}]: a uint8 array [height, width, channels] expected, got {im.dtype} {im.shape}")
            field.add(camera=camera, height=im.shape[0], width=im.shape[1], channels=im.shape[2], dtype="uint8",
                      data=np.ascontiguousarray(im).tobytes())

    def _request(self, state, images=None, instruction=None, seed=None, request_id=0):
        r = self.pb.ActRequest(state=_floats(state, "state").tolist(), request_id=request_id)
        self._add_images(r.images, images, "images")
        if instruction:
            r.instruction = instruction
        if seed is not None:
            r.seed = int(seed)
        return r

    @staticmethod
    def _chunk(resp) -> np.ndarray:
        a = np.asarray(resp.actions, dtype=np.float32)
        return a.reshape(resp.horizon, resp.action_dim)

    def act(self, state, images=None, instruction=None, seed=None, info: dict | None = None) -> np.ndarray:
        """One observation -> the action chunk [horizon, action_dim]. `seed`: the chunk's noise from
        that seed (reproducible). `info`, if given, receives policy_version, inference_ms,
        queue_ms and batch_size."""
        resp = self._call(self._stub.Act, self._request(state, images, instruction, seed))
        if info is not None:
            info.update(policy_version=resp.policy_version, inference_ms=resp.inference_ms,
                        queue_ms=resp.queue_ms, batch_size=resp.batch_size)
        return self._chunk(resp)

    def stream(self, observations, seeds=None):
        """StreamAct: `observations` an iterable of states (or (state, images, instruction)
        tuples); yields (request_id, chunk or OtqlError, policy_version) in request order."""
        def requests():
            for i, o in enumerate(observations):
                state, images, instruction = (o if isinstance(o, tuple) else (o, None, None))
                seed = None if seeds is None else seeds[i]
                yield self._request(state, images, instruction, seed, request_id=i)

        try:
            for resp in self._stub.StreamAct(requests(), metadata=self._md, timeout=self.timeout):
                if resp.error:
                    yield resp.request_id, OtqlError(resp.error, self._grpc.StatusCode.INVALID_ARGUMENT), resp.policy_version
                else:
                    yield resp.request_id, self._chunk(resp), resp.policy_version
        except self._grpc.RpcError as e:
            raise OtqlError(f"{e.code().name}: {e.details()}", e.code()) from None

    def send_episode(self, states, actions, final_state, successes=None, rewards=None, timeout=False,
                     demo=False, policy_version=0, instruction="", client="otql_client", images=None,
                     final_images=None) -> dict:
        """One finished episode: states [T, state_dim] (the observation each action was taken in),
        actions [T, action_dim], final_state (the state after the last action), successes [T]
        (the task solved by action t), rewards [T] (optional; else success - 1). A policy with
        cameras: images[t] = the frames of states[t] (one uint8 [H, W, C] array per camera, as
        act() takes them) and final_images those of final_state; they are stored with the
        episode. Returns the acknowledgement once the server has stored it durably."""
        states = np.asarray(states, dtype=np.float32)
        actions = np.asarray(actions, dtype=np.float32)
        T = states.shape[0]
        if actions.shape[0] != T:
            raise ValueError(f"actions: {actions.shape[0]} rows for {T} states")
        succ = np.zeros(T, bool) if successes is None else np.asarray(successes, bool)
        ep = self.pb.Episode(final_state=_floats(final_state, "final_state").tolist(), instruction=instruction,
                             has_rewards=rewards is not None, timeout=timeout, demo=demo,
                             policy_version=policy_version, client=client)
        if images is not None and len(images) != T:
            raise ValueError(f"images: {len(images)} steps of frames for {T} states")
        for t in range(T):
            s = ep.steps.add(state=states[t].tolist(), action=actions[t].tolist(), success=bool(succ[t]),
                             reward=0.0 if rewards is None else float(rewards[t]))
            if images is not None:
                self._add_images(s.images, images[t], f"images[{t}]")
        self._add_images(ep.final_images, final_images, "final_images")
        ack = self._call(self._stub.SendEpisode, ep)
        return {"episode_id": ack.episode_id, "stored_episodes": ack.stored_episodes,
                "served_version": ack.served_version}
