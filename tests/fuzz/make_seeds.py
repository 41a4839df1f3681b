#!/usr/bin/env python3
"""Writes the seed corpora in tests/fuzz/corpus/<target>/ (small inputs made here, plus the
shipped config/scenarios/*.json). Deterministic; rerun after changing it and commit the result.
The FLAC/OGG/Opus/AIFF/AU audio seeds are converted from the generated WAV by ffmpeg (Debian).

    python3 tests/fuzz/make_seeds.py
"""
import json
import math
import os
import shutil
import struct
import subprocess
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
CORPUS = os.path.join(HERE, "corpus")
TOKEN = "fuzz-operator-token-0123456789"  # tests/fuzz/fuzz_server.hpp kToken


def write(target, name, data):
    d = os.path.join(CORPUS, target)
    os.makedirs(d, exist_ok=True)
    if isinstance(data, str):
        data = data.encode()
    with open(os.path.join(d, name), "wb") as f:
        f.write(data)


# --- audio ---------------------------------------------------------------------------------
def wav(samples, rate=16000, channels=1, bits=16, fmt=1, extensible=False):
    """A RIFF/WAVE file; `samples` are interleaved floats in [-1, 1]."""
    if fmt == 3:
        data = b"".join(struct.pack("<f", s) for s in samples)
    elif bits == 8:
        data = bytes(int(round(s * 127)) + 128 for s in samples)
    elif bits == 16:
        data = b"".join(struct.pack("<h", int(round(s * 32767))) for s in samples)
    elif bits == 24:
        data = b"".join(struct.pack("<i", int(round(s * 8388607)))[:3] for s in samples)
    else:
        data = b"".join(struct.pack("<i", int(round(s * 2147483647))) for s in samples)
    block = channels * bits // 8
    if extensible:
        sub = struct.pack("<HI", bits, (1 << channels) - 1) + struct.pack("<H", fmt) + \
            b"\x00\x00\x00\x00\x10\x00\x80\x00\x00\xaa\x00\x38\x9b\x71"
        fmtchunk = struct.pack("<HHIIHHH", 0xFFFE, channels, rate, rate * block, block, bits, 22) + sub
    else:
        fmtchunk = struct.pack("<HHIIHH", fmt, channels, rate, rate * block, block, bits)
    body = b"WAVE" + b"fmt " + struct.pack("<I", len(fmtchunk)) + fmtchunk + \
        b"data" + struct.pack("<I", len(data)) + data
    return b"RIFF" + struct.pack("<I", len(body)) + body


def tone(n, channels=1, freq=440.0, rate=16000, amp=0.5):
    out = []
    for i in range(n):
        for c in range(channels):
            out.append(amp * math.sin(2 * math.pi * freq * (c + 1) * i / rate))
    return out


def audio_seeds():
    write("audio_reader", "pcm16_mono_16k.wav", wav(tone(200)))
    write("audio_reader", "pcm8_mono_8k.wav", wav(tone(100, rate=8000), rate=8000, bits=8))
    write("audio_reader", "pcm24_stereo_48k.wav", wav(tone(120, 2, rate=48000), rate=48000, channels=2, bits=24))
    write("audio_reader", "pcm32_4ch.wav", wav(tone(50, 4), channels=4, bits=32))
    write("audio_reader", "float32_mono.wav", wav(tone(100), bits=32, fmt=3))
    write("audio_reader", "extensible_stereo.wav", wav(tone(80, 2), channels=2, bits=16, extensible=True))
    # A header that claims far more data than there is, and one with a zero rate.
    w = bytearray(wav(tone(64)))
    w[40:44] = struct.pack("<I", 0x7FFFFFF0)
    write("audio_reader", "lying_data_size.wav", bytes(w))
    w = bytearray(wav(tone(64)))
    w[24:28] = struct.pack("<I", 0)
    write("audio_reader", "zero_rate.wav", bytes(w))
    if shutil.which("ffmpeg"):
        with tempfile.TemporaryDirectory() as tmp:
            src = os.path.join(tmp, "src.wav")
            with open(src, "wb") as f:
                f.write(wav(tone(480, 2), channels=2))
            for name, args in [("tone.flac", ["-c:a", "flac"]), ("tone.ogg", ["-c:a", "libvorbis", "-q:a", "0"]),
                               ("tone.opus", ["-c:a", "libopus", "-b:a", "16k"]), ("tone.aiff", []), ("tone.au", []),
                               ("tone_alaw.wav", ["-c:a", "pcm_alaw"]), ("tone_adpcm.wav", ["-c:a", "adpcm_ms"])]:
                out = os.path.join(tmp, name)
                r = subprocess.run(["ffmpeg", "-v", "error", "-y", "-i", src, "-bitexact", "-map_metadata", "-1"] + args + [out])
                if r.returncode == 0:
                    with open(out, "rb") as f:
                        write("audio_reader", name, f.read())


# --- HTTP ----------------------------------------------------------------------------------
def req(method, target, headers=(), body=b"", host="127.0.0.1:8080", length=True):
    if isinstance(body, str):
        body = body.encode()
    lines = [f"{method} {target} HTTP/1.1", f"Host: {host}"]
    lines += list(headers)
    if length and (body or method in ("POST", "PUT")):
        lines.append(f"Content-Length: {len(body)}")
    return ("\r\n".join(lines) + "\r\n\r\n").encode() + body


AUTH = f"Authorization: Bearer {TOKEN}"
JSON = "Content-Type: application/json"


def multipart(boundary, parts):
    out = b""
    for name, filename, ctype, data in parts:
        if isinstance(data, str):
            data = data.encode()
        disp = f'Content-Disposition: form-data; name="{name}"' + (f'; filename="{filename}"' if filename else "")
        out += f"--{boundary}\r\n{disp}\r\n".encode()
        if ctype:
            out += f"Content-Type: {ctype}\r\n".encode()
        out += b"\r\n" + data + b"\r\n"
    return out + f"--{boundary}--\r\n".encode()


def http_seeds():
    t = "http_request"
    write(t, "health", req("GET", "/api/health"))
    write(t, "state_auth", req("GET", "/api/state", [AUTH]))
    write(t, "head_root", req("HEAD", "/"))
    write(t, "static_range", req("GET", "/app.js", ["Range: bytes=2-9", 'If-None-Match: "x"']))
    write(t, "static_sub_dir", req("GET", "/sub/"))
    write(t, "traversal", req("GET", "/%2e%2e/secret.txt"))
    write(t, "openapi", req("GET", "/api/openapi.json", ["Connection: close"]))
    write(t, "trials_query", req("GET", "/api/trials?limit=5&offset=0&status=done&scenario=dog%5Fbark"))
    write(t, "trial", req("GET", "/api/trials/trial-fuzz-1"))
    write(t, "trial_media", req("GET", "/api/trials/trial-fuzz-1/media"))
    write(t, "trial_media_range", req("GET", "/api/trials/trial-fuzz-1/media/clip.wav", ["Range: bytes=-100", 'If-Range: "abc"']))
    write(t, "sessions_post", req("POST", "/api/sessions", [AUTH, JSON],
                                  json.dumps({"participant": "p7", "condition": "novice", "notes": "é ü",
                                              "metadata": {"age": 31}, "activate": False})))
    write(t, "session_put", req("PUT", "/api/sessions/nonexistent", [AUTH, JSON], '{"notes": "x"}'))
    write(t, "survey_post", req("POST", "/api/sessions/s1/surveys", [AUTH, JSON],
                                '{"answers": {"Q1": 3, "Q2": 4}, "trial_id": "trial-fuzz-1"}'))
    write(t, "config_get", req("GET", "/api/config"))
    write(t, "config_put", req("PUT", "/api/config", [AUTH, JSON], '{"audio": {"sensitivity": 0.7}}'))
    write(t, "robot", req("GET", "/api/robot"))
    write(t, "control_arm", req("POST", "/api/control/arm", [AUTH]))
    write(t, "control_fear_class", req("PUT", "/api/control/fear_class", [AUTH, JSON],
                                       '{"mode": "per_sound", "per_sound": {"dog_bark": "step_back"}}'))
    write(t, "control_sensitivity", req("PUT", "/api/control/sensitivity", [AUTH, JSON], '{"value": 0.25}'))
    write(t, "scenarios", req("GET", "/api/scenarios"))
    write(t, "scenario_get", req("GET", "/api/scenarios/dog_bark"))
    scenario = {"name": "mine", "sound": {"file": "bang.wav", "class": "door_slam", "azimuth_deg": -30},
                "scene": {"objects": []}, "expected_verdict": "not in view"}
    write(t, "scenario_put_multipart", req("PUT", "/api/scenarios/mine", [AUTH, "Content-Type: multipart/form-data; boundary=XyZ"],
                                           multipart("XyZ", [("scenario", None, "application/json", json.dumps(scenario)),
                                                             ("sound", "bang.wav", "audio/wav", wav(tone(40)))])))
    write(t, "scenario_put_json", req("PUT", "/api/scenarios/mine2", [AUTH, JSON], json.dumps(
        {"name": "mine2", "sound": {"file": "/usr/share/sounds/x.wav", "class": "dog_bark", "azimuth_deg": 10},
         "scene": {"objects": []}, "expected_verdict": "dog"})))
    write(t, "scenario_delete", req("DELETE", "/api/scenarios/mine", [AUTH]))
    write(t, "scenario_run", req("POST", "/api/scenarios/dog_bark/run", [AUTH, JSON], '{"seed": 7}'))
    write(t, "trigger_multipart", req("POST", "/api/trigger", [AUTH, 'Content-Type: multipart/form-data; boundary="b0"'],
                                      multipart("b0", [("sound", "s.wav", "audio/wav", wav(tone(64))),
                                                       ("azimuth_deg", None, None, "-45.5"),
                                                       ("elevation_deg", None, None, "10"),
                                                       ("scenario", None, None, "dog_bark"), ("seed", None, None, "3")])))
    write(t, "trigger_raw", req("POST", "/api/trigger?azimuth_deg=20&elevation_deg=-5&seed=2", [AUTH, "Content-Type: audio/wav"],
                                wav(tone(64))))
    chunked = (b"POST /api/sessions HTTP/1.1\r\nHost: localhost\r\n" + AUTH.encode() + b"\r\n" + JSON.encode() +
               b"\r\nTransfer-Encoding: chunked\r\nTrailer: X-Check\r\n\r\n"
               b"7\r\n{\"notes\r\n5;ext=1\r\n\": \"x\r\n2\r\n\"}\r\n0\r\nX-Check: 1\r\nX-Other: two\r\n\r\n")
    write(t, "chunked_trailers", chunked)
    # A trailer just over the 64 KiB limit (server.max_header_bytes; Beast cannot store a field
    # over 64 KiB and threw length_error from its parser before issue 20): a seed this large
    # also lets libFuzzer mutate inputs of that size from the start.
    big = (b"POST /api/control/stop HTTP/1.1\r\nHost: 127.0.0.1\r\n" + AUTH.encode() +
           b"\r\nTransfer-Encoding: chunked\r\n\r\n2\r\n{}\r\n0\r\nX-Big: " + b"t" * 66000 + b"\r\n\r\n")
    write(t, "chunked_big_trailer", big)
    write(t, "sessions_nested_65", req("POST", "/api/sessions", [AUTH, JSON], nested(65, '{"metadata": ', "}")))
    write(t, "pipelined", req("GET", "/api/health") + req("GET", "/api/scenarios") +
          req("POST", "/api/control/disarm", [AUTH]) + req("GET", "/nothing-here", ["Connection: close"]))
    ws_headers = ["Upgrade: websocket", "Connection: Upgrade", "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==",
                  "Sec-WebSocket-Version: 13"]
    write(t, "ws_upgrade", req("GET", "/ws", ws_headers + ["Origin: http://127.0.0.1:8080"]))
    write(t, "ws_upgrade_wrong_path", req("GET", "/api/ws?x=%ff", ws_headers))
    write(t, "ws_plain_get", req("GET", "/ws"))
    write(t, "too_large", req("POST", "/api/sessions", [AUTH, JSON, "Content-Length: 999999999999"], length=False))
    write(t, "http10_keepalive", b"GET /api/health HTTP/1.0\r\nHost: 127.0.0.1\r\nConnection: keep-alive\r\n\r\n")
    write(t, "bad_host", req("GET", "/api/health", host="evil.example"))
    write(t, "instruments", req("GET", "/api/instruments", [AUTH]))
    write(t, "study_post", req("POST", "/api/studies", [AUTH, JSON], json.dumps(study_definition())))
    write(t, "studies_get", req("GET", "/api/studies/1/results", [AUTH]))
    write(t, "analyze_csv", req("POST", "/api/analyze?group=group&items=Q1,Q2", [AUTH, "Content-Type: text/csv"],
                                "participant,group,Q1,Q2\np1,expert,2,3\np2,expert,3,3\np3,novice,4,1\np4,novice,5,2\n"))
    write(t, "participant", req("GET", "/api/participant/abcdef0123"))
    write(t, "study_page", req("GET", "/study/participant.html"))
    write(t, "options", req("OPTIONS", "*"))


# --- JSON bodies, WebSocket, scenarios, studies ----------------------------------------------
def study_definition():
    return {"title": "Pilot", "instrument": "startle_fear_module", "groups": ["expert", "non-expert"],
            "videos": [{"title": "trial 1", "url": "/api/trials/trial-fuzz-1/video"},
                       {"title": "web", "url": "https://example.org/v.mp4"}],
            "options": {"required": ["Q1", "Q2"], "randomize_item_order": True, "comment": False,
                        "consent_text": "I agree.", "thank_you_text": "Thanks!"}}


def nested(depth, prefix="", suffix=""):
    """Arrays nested `depth` deep inside prefix/suffix (the JSON depth limit is 64)."""
    return prefix + "[" * depth + "]" * depth + suffix


def json_seeds():
    t = "json_body"
    write(t, "session", json.dumps({"participant": "p1", "condition": "expert", "notes": "", "metadata": {"a": [1, 2]},
                                    "activate": True}))
    write(t, "config_patch", '{"server": {"public_read": false}, "audio": {"sensitivity": 0.5}}')
    write(t, "fear_class", '{"mode": "fixed", "class": "step_back"}')
    write(t, "numbers", '{"value": 1e308, "seed": 18446744073709551615, "azimuth_deg": -180.0, "n": -0, "f": 1.5e-320}')
    write(t, "unicode", '{"name": "\\u00e9\\ud83d\\ude00", "x": "\u00fc\u20ac"}')
    write(t, "survey", '{"answers": {"Q1": 3, "Q2": null}, "trial_id": "trial-fuzz-1"}')
    write(t, "nested", '{"a": {"b": {"c": [[[{"d": []}]]]}}}')
    write(t, "empty", "")
    write(t, "array", "[1, 2, 3]")
    write(t, "nested_63", nested(62, '{"a": ', "}"))
    write(t, "nested_65", nested(64, '{"a": ', "}"))
    # A first line ending in CR LF is the Content-Type (json_body_fuzzer.cpp).
    write(t, "content_type", 'application/json; charset=utf-8\r\n{"notes": "x"}')
    write(t, "content_type_other", b'text/plain\xff\r\n{"notes": "x"}')

    t = "ws_message"
    write(t, "subscribe", '{"type": "subscribe", "topics": ["trial", "frames", "audio_level"], "id": 1}')
    write(t, "unsubscribe", '{"type": "unsubscribe", "topics": ["state"], "id": "u"}')
    write(t, "ping", '{"type": "ping", "t": 12.5, "id": [1, {"k": null}]}')
    write(t, "set_rate", '{"type": "set_rate", "topic": "frames", "max_hz": 5}')
    write(t, "stats", '{"type": "stats"}')
    write(t, "control_no_auth", '{"type": "control", "action": "arm", "id": 2}')
    write(t, "auth_control", f'{{"type": "auth", "token": "{TOKEN}"}}\n'
                             '{"type": "control", "action": "fear_class", "mode": "fixed", "class": "cover_face"}\n'
                             '{"type": "control", "action": "sensitivity", "value": 0.3}\n'
                             '{"type": "control", "action": "run", "scenario": "dog_bark", "seed": 5}\n'
                             '{"type": "control", "action": "stop", "reason": "enough"}')
    write(t, "bad", '{"type": 7}\n[1]\n{"type": "subscribe", "topics": "trial"}\nnot json')
    write(t, "big_ping", '{"type": "ping", "t": "' + "p" * 60000 + '"}')  # near the 64 KiB message limit
    write(t, "nested_ping", '{"type": "ping", "t": ' + nested(70) + '}')

    t = "scenario_file"
    src = os.path.join(ROOT, "config", "scenarios")
    for name in sorted(os.listdir(src)):
        if name.endswith(".json"):
            with open(os.path.join(src, name), "rb") as f:
                write(t, name, f.read())
    write(t, "minimal.json", '{"name": "m", "sound": {"file": "a.wav", "class": "x", "azimuth_deg": 0}, '
                             '"scene": {"objects": []}, "expected_verdict": "not in view"}')
    write(t, "relative_photo.json", json.dumps({
        "name": "r", "description": "relative paths resolve against the file",
        "sound": {"file": "sounds/bang.wav", "class": "door_slam", "azimuth_deg": 180, "elevation_deg": -90,
                  "distance_m": 30, "gain_db": -40, "max_seconds": 0.2},
        "room": {"rt60_s": 2, "noise_dbfs": -120},
        "scene": {"objects": [{"object": "door", "photo": "../photos/door.png", "crop": [0, 0, 1, 1],
                               "azimuth_deg": -180, "distance_m": 0.3, "height_m": 5, "base_height_m": 3}]},
        "expected_verdict": "door"}))
    write(t, "nested.json", nested(70, '{"name": "n", "room": ', "}"))

    t = "study_definition"
    write(t, "pilot.json", json.dumps(study_definition()))
    write(t, "minimal.json", '{"title": "T", "instrument": "godspeed", "groups": ["a"]}')
    write(t, "nested.json", nested(70, '{"title": "T", "instrument": "godspeed", "groups": ["a"], "videos": ', "}"))
    write(t, "all_required.json", json.dumps({"title": "G", "instrument": "godspeed", "groups": ["x", "y", "z"],
                                              "options": {"required": "all", "consent_text": ""}}))


def main():
    if os.path.isdir(CORPUS):
        shutil.rmtree(CORPUS)
    audio_seeds()
    http_seeds()
    json_seeds()


if __name__ == "__main__":
    main()
