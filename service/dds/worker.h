#pragma once
/// Worker processes of `motif serve`. Ipopt 3.11.9 + MUMPS is not re-entrant, so each worker
/// is its own process (`motif serve --worker`, started by the server with fork/exec) solving
/// one request at a time.
///
/// Pipe protocol: frames of an 8-byte little-endian length followed by that many bytes of CBOR
/// (RFC 8949, nlohmann::json::to_cbor) of one object. CBOR keeps every double bit for bit and
/// costs no number formatting or parsing, which JSON text did (about half the service's CPU).
///   server → worker, on the worker's stdin, first after the start:
///     {"preload": [robot description or URDF path, ...]}: loaded once (SharedRobot: URDF model and
///      description) before any request, and shared by every request the worker solves;
///   then per request:
///     {"id": request id, "request": PortableRequest.request, "poses": PortableRequest.poses,
///      "deadline_in": s left until the request's deadline (absent: none)}
///   worker → server, on fd 3:
///     {"id": request id, "result": the result JSON (SolveRequest / InvalidResult)}
///   worker stdout: Ipopt's iteration lines (print_level 5), which the server reads as
///     progress (iteration, cost). NLopt backends print nothing: no intermediate progress.
/// The worker exits when its stdin closes, and is killed with its server (PR_SET_PDEATHSIG).
#include "service/dds/convert.h"

#include <nlohmann/json.hpp>

namespace motif::dds {

/// Writes one frame to `fd`, all of it (retrying on EINTR); false if the pipe failed.
bool WriteFrame(int fd, const nlohmann::json& message);
/// One frame of the pipe protocol.
std::string EncodeFrame(const nlohmann::json& message);
/// Takes the first complete frame off `buffer` into `message`; false if none is complete yet.
/// Throws InputError for a frame whose length exceeds `max_bytes` or whose CBOR is malformed
/// (the frame is dropped).
bool TakeFrame(std::string& buffer, nlohmann::json& message, std::size_t max_bytes = std::size_t{1} << 30);

/// The worker loop (reads jobs from `in_fd`, writes results to `out_fd`); returns 0 at EOF.
int RunWorker(int in_fd, int out_fd);

/// Solves one job in this process: Materialise, BuildSession, SolveRequest, and the re-check
/// that a "converged" result keeps the requested clearance and the joint limits (otherwise
/// status "failed" naming the check). `deadline_in` < 0: none; else the solver's time limit is
/// cut so that the result is ready by then.
nlohmann::json SolveJob(const PortableRequest& request, const std::string& source, double deadline_in);

/// Re-checks a converged result (the clearance check held, or min clearance ≥ clearance without
/// one; joint-limit margin ≥ 0); turns it into "clearance not held" or "joint limit crossed"
/// (the movement layer's statuses) with a message saying which check failed. Other statuses are
/// left alone.
void RecheckResult(nlohmann::json& result);

}  // namespace motif::dds
