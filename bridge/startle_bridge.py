#!/usr/bin/env python
# The NAOqi bridge: runs next to NAOqi (Python 2.7 `naoqi` SDK or Python 3 `qi`), connects to
# startle over WebSocket, streams the 4 microphones and camera images, and executes turn /
# motion / speech commands. `--fake` runs the same protocol without a robot (startle's tests).
# Protocol: PROTOCOL.md next to this file.
from __future__ import print_function

import argparse
import json
import math
import os
import random
import struct
import sys
import threading
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from ws_client import WebSocket, WebSocketClosed  # noqa: E402

HEAD_SPEED = 8.26797   # rad/s, NAO V5 HeadYaw no-load (nao.md 1.5)
ARM_JOINTS = ["LShoulderPitch", "LShoulderRoll", "LElbowYaw", "LElbowRoll", "LWristYaw",
              "RShoulderPitch", "RShoulderRoll", "RElbowYaw", "RElbowRoll", "RWristYaw"]


def audio_message(channels_interleaved_pcm16, frames, rate, robot_t):
    return struct.pack("<BBHIId", 1, 4, 0, rate, frames, robot_t) + channels_interleaved_pcm16


def image_message(cmd_id, data, fmt):
    return struct.pack("<BBHIII", 2, fmt, 0, cmd_id, len(data), 0) + data


def encode_jpeg(rgb, width, height, quality=70):
    """JPEG bytes of a raw RGB image with whichever encoder this Python has (PIL or OpenCV),
    or None when it has neither (the bridge then sends raw RGB)."""
    try:
        from PIL import Image
        import io
        out = io.BytesIO()
        Image.frombytes("RGB", (width, height), rgb).save(out, "JPEG", quality=quality)
        return out.getvalue()
    except Exception:
        pass
    try:
        import cv2
        import numpy
        bgr = numpy.frombuffer(rgb, dtype=numpy.uint8).reshape(height, width, 3)[:, :, ::-1]
        ok, buf = cv2.imencode(".jpg", bgr, [cv2.IMWRITE_JPEG_QUALITY, quality])
        return buf.tobytes() if ok else None
    except Exception:
        return None


class FakeRobot(object):
    """A robot without NAOqi: joints move at NAO's head speed, the camera returns a given JPEG,
    the microphones give noise plus tone bursts at chosen times."""

    def __init__(self, args):
        self.args = args
        self.t0 = time.time()
        self.angles = dict((j, 0.0) for j in ["HeadYaw", "HeadPitch", "BodyYaw"] + ARM_JOINTS)
        self.lock = threading.Lock()
        self.stop_event = threading.Event()
        with open(args.fake_image, "rb") as f:
            self.jpeg = f.read()
        self.sounds = [float(s) for s in args.fake_sound_at.split(",") if s]
        self.hello = {"robot": "fake NAO", "backend": "fake",
                      "audio": {"sample_rate": 16000, "channels": 4},
                      "camera": {"width": 640, "height": 480, "hfov_deg": 60.9, "vfov_deg": 47.6}}

    def audio_blocks(self, send):
        rate, frames = 16000, 640
        rnd = random.Random(1)
        noise = [int(rnd.gauss(0, 20)) for _ in range(frames * 4)]
        n = 0
        while not self.stop_event.is_set():
            start = n * frames / float(rate)
            delay = self.t0 + start + frames / float(rate) - time.time()
            if delay > 0:
                time.sleep(delay)
            samples = list(noise)
            for s in self.sounds:
                for k in range(frames):
                    t = start + k / float(rate) - s
                    if 0 <= t < self.args.fake_sound_seconds:
                        v = int(12000 * math.sin(2 * math.pi * self.args.fake_tone_hz * t))
                        for c in range(4):
                            samples[4 * k + c] += v
            send(audio_message(struct.pack("<%dh" % len(samples), *samples), frames, rate, start))
            n += 1

    def _move(self, targets, duration):
        with self.lock:
            start = dict((j, self.angles[j]) for j in targets)
        t_end = time.time() + duration
        while not self.stop_event.is_set():
            u = 1.0 - max(0.0, t_end - time.time()) / duration if duration > 0 else 1.0
            with self.lock:
                for j, a in targets.items():
                    self.angles[j] = start[j] + u * (a - start[j])
            if u >= 1.0:
                return
            time.sleep(0.01)

    def turn(self, head_yaw, head_pitch, body_yaw):
        with self.lock:
            d = max(abs(head_yaw - self.angles["HeadYaw"]), abs(head_pitch - self.angles["HeadPitch"]),
                    abs(body_yaw - self.angles["BodyYaw"]))
        self._move({"HeadYaw": head_yaw, "HeadPitch": head_pitch, "BodyYaw": body_yaw}, d / HEAD_SPEED)

    def play(self, names, angles, times):
        t_prev = 0.0
        for k in range(len(times[0])):
            self._move(dict((n, angles[j][k]) for j, n in enumerate(names)), times[0][k] - t_prev)
            t_prev = times[0][k]
            if self.stop_event.is_set():
                return

    def capture(self):
        time.sleep(0.03)
        with self.lock:
            pose = (self.angles["HeadYaw"], self.angles["HeadPitch"], self.angles["BodyYaw"])
        return self.jpeg, 0, 640, 480, pose

    def live_frame(self):
        with self.lock:
            pose = (self.angles["HeadYaw"], self.angles["HeadPitch"], self.angles["BodyYaw"])
        return self.jpeg, 0, 640, 480, pose

    def say(self, text):
        d = 0.06 * len(text)
        time.sleep(d)
        return d

    def state(self):
        with self.lock:
            return dict(self.angles)

    def stop(self):
        pass


class NaoqiRobot(object):
    """The real NAO through libqi (Python 3 `qi`) or the NAOqi 2.x Python 2.7 SDK."""

    def __init__(self, args):
        self.args = args
        self.body_yaw = 0.0
        self.send_audio = None
        url = "tcp://%s:%d" % (args.robot_ip, args.robot_port)
        try:
            import qi  # Python 3 libqi
            self.session = qi.Session()
            self.session.connect(url)
            get = self.session.service
            self.backend = "qi"
        except ImportError:
            from naoqi import ALProxy  # Python 2.7 NAOqi SDK
            get = lambda name: ALProxy(name, args.robot_ip, args.robot_port)  # noqa: E731
            self.backend = "naoqi"
            self.session = None
        self.motion = get("ALMotion")
        self.video = get("ALVideoDevice")
        self.tts = get("ALTextToSpeech")
        self.audio = get("ALAudioDevice")
        try:
            get("ALAutonomousLife").setState("disabled")  # Basic Awareness would fight the head turn
        except Exception:
            pass
        self.motion.wakeUp()
        self.camera = self.video.subscribeCamera("startle_bridge", 0, 2, 11, 15)  # top, VGA, RGB, 15 fps
        self.hello = {"robot": "NAO", "backend": self.backend,
                      "audio": {"sample_rate": 48000, "channels": 4},
                      "camera": {"width": 640, "height": 480, "hfov_deg": 60.9, "vfov_deg": 47.6}}

    def audio_blocks(self, send):
        self.send_audio = send
        bridge = self

        class Receiver(object):
            def processRemote(self, nb_channels, nb_samples, timestamp, buffer):
                """ALAudioDevice callback: 4 interleaved int16 channels at 48 kHz."""
                if nb_channels != 4:
                    return
                t = timestamp[0] + timestamp[1] * 1e-6
                bridge.send_audio(audio_message(bytes(buffer), nb_samples, 48000, t))

        if self.backend == "qi":
            self.session.registerService("StartleAudio", Receiver())
        else:
            from naoqi import ALBroker, ALModule

            class StartleAudio(ALModule):
                def processRemote(self, nb_channels, nb_samples, timestamp, buffer):
                    """ALAudioDevice callback."""
                    Receiver().processRemote(nb_channels, nb_samples, timestamp, buffer)
            self.broker = ALBroker("startle_broker", "0.0.0.0", 0, self.args.robot_ip, self.args.robot_port)
            globals()["StartleAudio"] = StartleAudio("StartleAudio")
        self.audio.setClientPreferences("StartleAudio", 48000, 0, 0)  # all channels, interleaved
        self.audio.subscribe("StartleAudio")

    def turn(self, head_yaw, head_pitch, body_yaw):
        d_body = body_yaw - self.body_yaw
        if abs(d_body) > 1e-3:
            self.motion.moveTo(0.0, 0.0, d_body)
            self.body_yaw = body_yaw
        d = max(abs(head_yaw - self.motion.getAngles("HeadYaw", True)[0]), 0.05)
        t = max(d / (0.9 * HEAD_SPEED), 0.1)
        self.motion.angleInterpolation(["HeadYaw", "HeadPitch"], [head_yaw, head_pitch], [t, t], True)

    def play(self, names, angles, times):
        self.motion.angleInterpolation(names, angles, times, True)

    def capture(self):
        time.sleep(0.07)  # at least one frame after the head stopped (nao.md 3.5)
        img = self.video.getImageRemote(self.camera)
        yaw, pitch = self.motion.getAngles(["HeadYaw", "HeadPitch"], True)
        return bytes(img[6]), 1, img[0], img[1], (yaw, pitch, self.body_yaw)

    def live_frame(self):
        # The current image, no settle delay: the dashboard's live panel, not a trial's picture.
        # JPEG when this Python can encode it (15 raw VGA frames/s would be 14 MB/s of Wi-Fi).
        img = self.video.getImageRemote(self.camera)
        yaw, pitch = self.motion.getAngles(["HeadYaw", "HeadPitch"], True)
        w, h, rgb = img[0], img[1], bytes(img[6])
        jpeg = encode_jpeg(rgb, w, h)
        if jpeg is not None:
            return jpeg, 0, w, h, (yaw, pitch, self.body_yaw)
        return rgb, 1, w, h, (yaw, pitch, self.body_yaw)

    def say(self, text):
        t = time.time()
        self.tts.say(text)
        return time.time() - t

    def state(self):
        names = ["HeadYaw", "HeadPitch"] + ARM_JOINTS
        out = dict(zip(names, self.motion.getAngles(names, True)))
        out["BodyYaw"] = self.body_yaw
        return out

    def stop(self):
        self.motion.killAll()


def serve(args, robot):
    ws = WebSocket(args.url)
    hello = dict(robot.hello)
    hello.update({"type": "hello", "protocol": 1})
    ws.send_text(json.dumps(hello))
    is_text, msg = ws.recv()
    reply = json.loads(msg.decode("utf-8"))
    if reply.get("type") != "welcome":
        raise SystemExit("startle refused the bridge: %s" % reply)
    print("bridge: connected to %s" % args.url)
    sys.stdout.flush()

    def send_json(m):
        ws.send_text(json.dumps(m))

    def safe_audio(data):
        try:
            ws.send_binary(data)
        except Exception:
            robot.stop_event.set() if hasattr(robot, "stop_event") else None

    threading.Thread(target=robot.audio_blocks, args=(safe_audio,)).start() if isinstance(robot, FakeRobot) \
        else robot.audio_blocks(safe_audio)
    counts = {}

    def run_motion(cmd, fn):
        try:
            fn()
            send_json({"type": "done", "id": cmd["id"]})
        except Exception as e:  # the motion failed on the robot
            send_json({"type": "error", "id": cmd["id"], "message": str(e)})

    while True:
        is_text, msg = ws.recv()
        if not is_text:
            continue
        cmd = json.loads(msg.decode("utf-8"))
        kind = cmd.get("type")
        counts[kind] = counts.get(kind, 0) + 1
        if args.fake_exit_after and args.fake_exit_after == "%s:%d" % (kind, counts[kind]):
            print("bridge: exiting abruptly on %s #%d (--fake-exit-after)" % (kind, counts[kind]))
            sys.stdout.flush()
            os._exit(3)
        try:
            if kind == "turn":
                send_json({"type": "ack", "id": cmd["id"]})
                threading.Thread(target=run_motion, args=(cmd, lambda: robot.turn(
                    cmd["head_yaw"], cmd["head_pitch"], cmd["body_yaw"]))).start()
            elif kind == "play":
                send_json({"type": "ack", "id": cmd["id"]})
                threading.Thread(target=run_motion, args=(cmd, lambda: robot.play(
                    cmd["names"], cmd["angles"], cmd["times"]))).start()
            elif kind in ("capture", "live_frame"):
                data, fmt, w, h, pose = robot.capture() if kind == "capture" else robot.live_frame()
                send_json({"type": "image", "id": cmd["id"], "width": w, "height": h, "head_yaw": pose[0],
                           "head_pitch": pose[1], "body_yaw": pose[2], "hfov_deg": 60.9, "vfov_deg": 47.6})
                ws.send_binary(image_message(cmd["id"], data, fmt))
            elif kind == "say":
                threading.Thread(target=lambda c=cmd: send_json(
                    {"type": "spoken", "id": c["id"], "duration_s": robot.say(c["text"])})).start()
            elif kind == "state":
                send_json({"type": "state", "id": cmd["id"], "angles": robot.state()})
            elif kind == "stop":
                robot.stop()
                send_json({"type": "stopped", "id": cmd["id"]})
            else:
                send_json({"type": "error", "id": cmd.get("id", 0), "message": "unknown command %s" % kind})
        except WebSocketClosed:
            raise
        except Exception as e:
            send_json({"type": "error", "id": cmd.get("id", 0), "message": str(e)})


def main():
    p = argparse.ArgumentParser(description="startle's NAOqi bridge")
    p.add_argument("--url", default="ws://127.0.0.1:9560/", help="startle's bridge endpoint")
    p.add_argument("--robot-ip", default="127.0.0.1")
    p.add_argument("--robot-port", type=int, default=9559)
    p.add_argument("--fake", action="store_true", help="no robot: the test double of PROTOCOL.md")
    p.add_argument("--fake-image", default="/usr/share/darknet/data/dog.jpg")
    p.add_argument("--fake-sound-at", default="", help="comma-separated seconds after start for tone bursts")
    p.add_argument("--fake-sound-seconds", type=float, default=0.5)
    p.add_argument("--fake-tone-hz", type=float, default=500.0)
    p.add_argument("--fake-exit-after", default="", help="KIND:N: die abruptly on the Nth command of KIND")
    args = p.parse_args()
    robot = FakeRobot(args) if args.fake else NaoqiRobot(args)
    try:
        serve(args, robot)
    except WebSocketClosed as e:
        print("bridge: connection closed: %s" % e)
    finally:
        if hasattr(robot, "stop_event"):
            robot.stop_event.set()
    os._exit(0)


if __name__ == "__main__":
    main()
