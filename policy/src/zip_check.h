// A whole-archive integrity check of a model file (a zip written by Torch) before Torch reads it
// (Torch-free).
#pragma once

#include <string>

namespace fmp::policy {

/// Checks that `bytes` is one whole zip archive (end record, central directory and every local
/// entry inside the bytes) whose every entry is stored or deflated and matches its CRC-32.
/// Throws fmp::Error "<what>: not a model file written by `fmp train`, or a damaged one (<reason>)"
/// naming the entry otherwise. LibTorch 1.13 does not check
/// CRCs, and some corrupted archives crash its TorchScript type parser (fuzz/known/model/); a
/// corrupted file stops here instead. It does not make a crafted file with valid CRCs safe.
void checkZipArchive(const std::string& bytes, const std::string& what);

}  // namespace fmp::policy
