// libFuzzer harness: array blobs as the database stores them (bytes + shape JSON), through
// every decoder. The input is the shape JSON, a NUL byte, then the blob.
#include <cstring>

#include "fmp/core/error.h"
#include "fmp/db/blob.h"
#include "fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const uint8_t* nul = static_cast<const uint8_t*>(std::memchr(data, 0, size));
  if (nul == nullptr) return 0;
  const std::string shape = fmp::fuzz::text(data, static_cast<size_t>(nul - data));
  const std::vector<uint8_t> bytes(nul + 1, data + size);
  auto attempt = [](auto&& decode) {
    try {
      decode();
    } catch (const fmp::Error&) {
    }
  };
  attempt([&] { (void)fmp::db::decodeF64Matrix(bytes, shape, "fuzz"); });
  attempt([&] { (void)fmp::db::decodeF64Vector(bytes, shape, "fuzz"); });
  attempt([&] { (void)fmp::db::decodePose(bytes, shape, "fuzz"); });
  attempt([&] { (void)fmp::db::decodeF32Points(bytes, shape, "fuzz"); });
  attempt([&] { (void)fmp::db::decodeI32Faces(bytes, shape, "fuzz"); });
  for (fmp::db::DType dtype :
       {fmp::db::DType::Float32, fmp::db::DType::Float64, fmp::db::DType::Int32}) {
    attempt([&] {
      const fmp::db::Array a = fmp::db::makeArray(dtype, bytes, shape, "fuzz");
      (void)fmp::db::toF32(a, "fuzz");
      (void)fmp::db::toF64(a, "fuzz");
      (void)fmp::db::toI32(a, "fuzz");
    });
  }
  return 0;
}
