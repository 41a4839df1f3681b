// Support for the fuzz targets that talk to the server (http_request, ws_message): the real
// ServerApp (REST routes, study routes, static files, StreamHub, HttpServer) on a loopback port
// in this process, with a scratch data dir, a known operator token, a stored trial with media,
// and a FuzzController that handles uploads the way FearTrialController does (decode the sound,
// load the scenario) without running a pipeline.
#pragma once
#include "tests/fuzz/fuzz_util.hpp"

namespace startle::fuzz {

// The operator token the fuzzed server accepts (also in the seeds and the dictionary).
inline constexpr const char* kToken = "fuzz-operator-token-0123456789";
// Written next to the web root and into the data dir; a response that contains it read a file
// it must not serve (path traversal).
inline constexpr const char* kSecret = "STARTLE-FUZZ-SECRET-b6c1e0";
// Id of the trial stored at start (it has a media file "clip.wav").
inline constexpr const char* kTrialId = "trial-fuzz-1";

class FuzzServer {
 public:
  // The process-wide server, started on first use. Every `reset_every` calls of next_input() it
  // is rebuilt on a fresh data dir so that what inputs create (sessions, scenarios, studies)
  // cannot grow without bound.
  static FuzzServer& get();
  unsigned short port() const;
  // Counts an input; rebuilds the server when it is due (call between inputs).
  void next_input();
  // Whether the next call of next_input() rebuilds the server (close clients first).
  bool reset_due() const;
  // Returns once every I/O thread of the server has finished what it was doing (each one runs
  // a handler that waits for the others). Called at the end of each input: a client can see its
  // connection close while a server thread is still unwinding an exception, and a crash after
  // the input returned would be blamed on the next input (or on none).
  void quiesce();

 private:
  FuzzServer();
  void start();
  void stop();
  struct Impl;
  Impl* impl_;
};

}  // namespace startle::fuzz
