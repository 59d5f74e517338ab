// The model file: a Torch archive of the network's parameters and fmp's metadata JSON, written
// atomically and read with every Torch error turned into fmp's one-line error naming the file.
#include <filesystem>
#include <fstream>
#include <sstream>

#include "fmp/core/error.h"
#include "fmp/core/hash.h"
#include "model.h"
#include "zip_check.h"

namespace fmp::policy {

void saveModelFile(const std::string& path, FlowNet& net, const nlohmann::json& metadata) {
  torch::serialize::OutputArchive archive;
  archive.write("metadata", c10::IValue(metadata.dump()));
  torch::serialize::OutputArchive params;
  net->to(torch::kCPU);
  net->save(params);
  archive.write("net", params);
  const std::string tmp = path + ".tmp";
  try {
    archive.save_to(tmp);
  } catch (const c10::Error& e) {
    throw Error(path + ": cannot write the model file (" + std::string(e.what_without_backtrace()) +
                ")");
  }
  std::filesystem::rename(tmp, path);
}

namespace {

std::string readBytes(const std::string& path) {
  if (!std::filesystem::exists(path)) throw Error(path + ": no such model file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path + ": cannot read the model file");
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// The hashes a model file records (dataset, robot URDF) in contentHash's spelling: files written
/// before it carry bare digits.
void canonicalizeHashes(nlohmann::json& metadata) {
  if (!metadata.is_object()) return;
  if (metadata.contains("dataset_hash") && metadata["dataset_hash"].is_string())
    metadata["dataset_hash"] = canonicalHash(metadata["dataset_hash"].get<std::string>());
  if (metadata.contains("robot") && metadata["robot"].is_object()) {
    nlohmann::json& robot = metadata["robot"];
    if (robot.contains("urdf_hash") && robot["urdf_hash"].is_string())
      robot["urdf_hash"] = canonicalHash(robot["urdf_hash"].get<std::string>());
  }
}

}  // namespace

std::string torchMessage(const std::exception& e) {
  const auto* c10 = dynamic_cast<const c10::Error*>(&e);
  const std::string raw = c10 != nullptr ? c10->what_without_backtrace() : e.what();
  // One line: Torch's messages span several.
  std::string text;
  for (char c : raw) {
    const bool space = c == '\n' || c == '\r' || c == '\t' || c == ' ';
    if (space && (text.empty() || text.back() == ' ')) continue;
    text += space ? ' ' : c;
  }
  while (!text.empty() && text.back() == ' ') text.pop_back();
  return text.substr(0, 300);
}

std::string modelFileHash(const std::string& path) { return contentHash(readBytes(path)); }

ModelFile openModelFile(const std::string& path) {
  ModelFile file;
  file.path = path;
  const std::string bytes = readBytes(path);
  file.hash = contentHash(bytes);
  checkZipArchive(bytes, path);  // before Torch: its parsers do not survive every damaged file
  c10::IValue value;
  bool has_metadata = false;
  try {
    file.archive.load_from(bytes.data(), bytes.size());
    has_metadata = file.archive.try_read("metadata", value) && value.isString();
  } catch (const std::exception& e) {
    throw Error(path + ": not a model file written by `fmp train` (" + torchMessage(e) + ")");
  }
  if (!has_metadata)
    throw Error(path + ": model file has no metadata (not written by `fmp train`)");
  try {
    file.metadata = nlohmann::json::parse(value.toStringRef());
  } catch (const nlohmann::json::exception& e) {
    throw Error(path + ": model metadata is not valid JSON: " + e.what());
  }
  canonicalizeHashes(file.metadata);
  return file;
}

void loadModelParameters(ModelFile& file, FlowNet& net) {
  torch::serialize::InputArchive params;
  try {
    if (!file.archive.try_read("net", params))
      throw Error(file.path + ": model file has no parameters");
    net->load(params);
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    throw Error(file.path + ": parameters do not match the model config (" + torchMessage(e) + ")");
  }
}

}  // namespace fmp::policy
