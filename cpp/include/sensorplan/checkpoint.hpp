// Checkpoints of the NSGA-II engine (nsga2.hpp): its whole state in one file, so that a resumed run
// ends bit-identical to an uninterrupted one.
//
// Layout (native byte order): magic, version, the fingerprint (n_var, n_obj, pop_size, bounds,
// periodic flags, tag), then generation, evaluations, RNG state, the parents (X, F, violation,
// rank, crowding), the history, an end marker, and (since version 2) the CRC-32 (zlib) of every
// byte before it. The reader checks the CRC-32 before it believes any of the content, so a flipped
// bit, an overwritten block or a cut anywhere is refused as corrupted instead of resumed.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "sensorplan/nsga2.hpp"
#include "sensorplan/problem.hpp"

namespace sensorplan {

// Everything a checkpoint must agree with to be resumed by an engine on `problem` with `settings`,
// in readable form.
std::string checkpoint_fingerprint(const Problem& problem, const Nsga2Settings& settings);

// Writes the state atomically (a temporary file in the same directory, then rename).
void write_checkpoint(const std::string& path, const std::string& fingerprint, int generation, long evaluations,
                      const std::array<std::uint64_t, 4>& random_state, const Population& parents,
                      const std::vector<GenerationRecord>& history);

// Reads the state back, checking the fingerprint and that the arrays hold pop_size individuals of
// n_var genes and n_obj objectives. Throws FileNotFound, ParseError (not a checkpoint, corrupted:
// a CRC-32 mismatch, or another format version) or InvalidArgument (written for another run).
void read_checkpoint(const std::string& path, const std::string& fingerprint, Eigen::Index pop_size, Eigen::Index n_var,
                     Eigen::Index n_obj, int& generation, long& evaluations, std::array<std::uint64_t, 4>& random_state,
                     Population& parents, std::vector<GenerationRecord>& history);

}  // namespace sensorplan
