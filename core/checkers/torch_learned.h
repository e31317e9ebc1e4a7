// Installs the libtorch learned checker (core/checkers/torch_checker.h) as the
// catalogue's factory for "learned" on devices other than the CPU engine
// (device=cuda, cuda:N, torch-cpu). Call once at the start of main, before
// any catalogue is used; processes built without libtorch cannot call it
// and answer those devices with FailedPrecondition.
#pragma once

namespace scn::checkers {

void InstallTorchLearnedDevices();

}  // namespace scn::checkers
