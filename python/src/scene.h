// fmp.Scene as the module holds it (a stored scene), and JSON values as Python objects.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>

#include "bindings.h"
#include "fmp/generator/scene_store.h"

namespace fmp::python {

/// One scenes row, loaded by generator::loadScene.
struct PyScene {
  int64_t id{0};
  generator::Scene scene;
};

/// The JSON value as plain Python objects (dicts, lists, str, int, float, bool, None).
py::object jsonToPython(const nlohmann::json& value);

}  // namespace fmp::python
