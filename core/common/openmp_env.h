// OpenMP wait policy for libtorch on small shared machines.
//
// libgomp spins on barriers by default. On a 2-core machine that other
// processes also use, a spinning thread steals the core its partner needs
// and every parallel region can cost a scheduler time slice: a training step
// of the test model measured 10x slower with two threads than with one
// (load average 4 on 2 cores). OMP_WAIT_POLICY=PASSIVE removes the penalty,
// but libgomp reads it only at program start.
#pragma once

namespace scn {

// If OMP_WAIT_POLICY is unset, sets it to PASSIVE and re-executes the
// current program with the same arguments (Linux /proc/self); returns only
// when nothing had to be done or the re-exec failed. Call first thing in
// main() or a subcommand, before any thread is started.
void EnsurePassiveOpenMpWait();

}  // namespace scn
