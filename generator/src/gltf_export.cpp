// Scene export through assimp (glTF, GLB, OBJ, PLY): the mesh, its points and the robot.
#include <assimp/material.h>
#include <assimp/scene.h>

#include <algorithm>
#include <assimp/Exporter.hpp>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <sstream>

#include "fmp/core/collision_world.h"
#include "fmp/core/error.h"
#include "fmp/core/hash.h"
#include "fmp/core/ik.h"
#include "fmp/core/kinematics.h"
#include "fmp/core/log.h"
#include "fmp/core/mesh_io.h"
#include "fmp/core/tessellate.h"
#include "fmp/db/provenance.h"
#include "fmp/generator/point_cloud.h"
#include "fmp/generator/scene_io.h"
#include "scene_io_detail.h"

namespace fmp::generator {
using namespace scene_io_detail;

namespace {

// ---------------------------------------------------------------------------------------------
// Export

/// One part of an exported file: triangles or points, all in the base frame.
struct ExportPart {
  std::string name;
  TriangleMesh mesh;                    ///< triangles (empty for a point part)
  std::vector<Eigen::Vector3f> points;  ///< points (empty for a triangle part)
  aiColor4D colour;
};

aiVector3D toAi(const Eigen::Vector3d& v) {
  return aiVector3D(static_cast<ai_real>(v.x()), static_cast<ai_real>(v.y()),
                    static_cast<ai_real>(v.z()));
}

/// Triangles are written per corner (3 vertices per face) with the face normal, so that every
/// viewer shades them flat instead of smoothing across the box edges of shared vertices.
aiMesh* triangleMesh(const ExportPart& part, unsigned material) {
  auto* out = new aiMesh();
  out->mName = aiString(part.name);
  out->mMaterialIndex = material;
  out->mPrimitiveTypes = aiPrimitiveType_TRIANGLE;
  const size_t faces = part.mesh.faces.size();
  out->mNumVertices = static_cast<unsigned>(3 * faces);
  out->mVertices = new aiVector3D[out->mNumVertices];
  out->mNormals = new aiVector3D[out->mNumVertices];
  out->mColors[0] = new aiColor4D[out->mNumVertices];
  out->mNumFaces = static_cast<unsigned>(faces);
  out->mFaces = new aiFace[out->mNumFaces];
  for (size_t f = 0; f < faces; ++f) {
    const Eigen::Vector3i& t = part.mesh.faces[f];
    const Eigen::Vector3d& a = part.mesh.vertices[static_cast<size_t>(t[0])];
    const Eigen::Vector3d& b = part.mesh.vertices[static_cast<size_t>(t[1])];
    const Eigen::Vector3d& c = part.mesh.vertices[static_cast<size_t>(t[2])];
    Eigen::Vector3d n = (b - a).cross(c - a);
    n = n.norm() > 0 ? Eigen::Vector3d(n.normalized()) : Eigen::Vector3d::UnitZ();
    aiFace& face = out->mFaces[f];
    face.mNumIndices = 3;
    face.mIndices = new unsigned[3];
    for (unsigned k = 0; k < 3; ++k) {
      const unsigned v = static_cast<unsigned>(3 * f) + k;
      out->mVertices[v] = toAi(part.mesh.vertices[static_cast<size_t>(t[static_cast<int>(k)])]);
      out->mNormals[v] = toAi(n);
      out->mColors[0][v] = part.colour;
      face.mIndices[k] = v;
    }
  }
  return out;
}

aiMesh* pointMesh(const ExportPart& part, unsigned material) {
  auto* out = new aiMesh();
  out->mName = aiString(part.name);
  out->mMaterialIndex = material;
  out->mPrimitiveTypes = aiPrimitiveType_POINT;
  out->mNumVertices = static_cast<unsigned>(part.points.size());
  out->mVertices = new aiVector3D[out->mNumVertices];
  out->mColors[0] = new aiColor4D[out->mNumVertices];
  out->mNumFaces = out->mNumVertices;
  out->mFaces = new aiFace[out->mNumFaces];
  for (unsigned i = 0; i < out->mNumVertices; ++i) {
    const Eigen::Vector3f& p = part.points[i];
    out->mVertices[i] = aiVector3D(p.x(), p.y(), p.z());
    out->mColors[0][i] = part.colour;
    out->mFaces[i].mNumIndices = 1;
    out->mFaces[i].mIndices = new unsigned[1]{i};
  }
  return out;
}

aiMaterial* material(const ExportPart& part) {
  auto* m = new aiMaterial();
  const aiString name(part.name);
  m->AddProperty(&name, AI_MATKEY_NAME);
  const aiColor3D diffuse(part.colour.r, part.colour.g, part.colour.b);
  m->AddProperty(&diffuse, 1, AI_MATKEY_COLOR_DIFFUSE);
  m->AddProperty(&part.colour, 1, AI_MATKEY_BASE_COLOR);
  return m;
}

const char* exporterId(ExportFormat format) {
  switch (format) {
    case ExportFormat::Gltf:
      return "gltf2";
    case ExportFormat::Glb:
      return "glb2";
    case ExportFormat::Obj:
      return "obj";
    case ExportFormat::Ply:
      return "ply";
  }
  return "gltf2";
}

}  // namespace

ExportFormat exportFormatFromName(const std::string& name) {
  const std::string n = lower(name);
  if (n == "gltf" || n == "gltf2") return ExportFormat::Gltf;
  if (n == "glb" || n == "glb2") return ExportFormat::Glb;
  if (n == "obj") return ExportFormat::Obj;
  if (n == "ply") return ExportFormat::Ply;
  throw Error("export format: expected gltf, glb, obj or ply, got '" + name + "'");
}

const char* exportFormatName(ExportFormat format) {
  switch (format) {
    case ExportFormat::Gltf:
      return "gltf";
    case ExportFormat::Glb:
      return "glb";
    case ExportFormat::Obj:
      return "obj";
    case ExportFormat::Ply:
      return "ply";
  }
  return "gltf";
}

void exportScene(const Scene& scene, const std::string& path, ExportFormat format,
                 const RobotModel* robot, const Eigen::VectorXd* robot_q, bool with_points) {
  if ((robot == nullptr) != (robot_q == nullptr)) {
    throw Error(path + ": exporting the robot needs both a robot model and a configuration");
  }
  std::vector<ExportPart> parts;
  ExportPart surface{"scene",
                     scene.mesh.faces.empty() ? obstaclesMesh(scene.obstacles) : scene.mesh,
                     {},
                     aiColor4D(0.7f, 0.7f, 0.7f, 1.0f)};
  if (!surface.mesh.faces.empty()) parts.push_back(std::move(surface));
  if (with_points && !scene.points.empty()) {
    parts.push_back({"points", {}, scene.points, aiColor4D(0.1f, 0.4f, 0.9f, 1.0f)});
  }
  if (robot != nullptr) {
    KinematicsData data(*robot);
    try {
      forwardKinematics(*robot, data, *robot_q);
    } catch (const Error& e) {
      throw Error(path + ": robot configuration: " + e.what());
    }
    ExportPart body{"robot", {}, {}, aiColor4D(0.95f, 0.55f, 0.1f, 1.0f)};
    for (size_t l = 0; l < robot->links().size(); ++l) {
      for (const PlacedShape& s : robot->links()[l].collision) {
        appendTransformed(body.mesh, tessellate(s.shape), data.base_T_link[l] * s.parent_T_shape);
      }
    }
    if (body.mesh.faces.empty()) {
      spdlog::warn("{}: robot '{}' has no collision geometry; no robot node written", path,
                   robot->name());
    } else {
      parts.push_back(std::move(body));
    }
  }
  if (parts.empty()) throw Error(path + ": the scene has no obstacles, mesh or points to export");

  auto out = std::make_unique<aiScene>();
  const unsigned n = static_cast<unsigned>(parts.size());
  out->mNumMeshes = n;
  out->mMeshes = new aiMesh*[n];
  out->mNumMaterials = n;
  out->mMaterials = new aiMaterial*[n];
  out->mRootNode = new aiNode("base");
  out->mRootNode->mNumChildren = n;
  out->mRootNode->mChildren = new aiNode*[n];
  for (unsigned i = 0; i < n; ++i) {
    const ExportPart& part = parts[i];
    out->mMeshes[i] = part.points.empty() ? triangleMesh(part, i) : pointMesh(part, i);
    out->mMaterials[i] = material(part);
    auto* node = new aiNode(part.name);
    node->mParent = out->mRootNode;
    node->mNumMeshes = 1;
    node->mMeshes = new unsigned[1]{i};
    out->mRootNode->mChildren[i] = node;
  }
  if (format == ExportFormat::Gltf || format == ExportFormat::Glb) {
    // glTF is +Y up: (x, y, z)_base -> (x, z, -y)_gltf.
    out->mRootNode->mTransformation = aiMatrix4x4(1, 0, 0, 0,   //
                                                  0, 0, 1, 0,   //
                                                  0, -1, 0, 0,  //
                                                  0, 0, 0, 1);
  }
  const std::filesystem::path parent = std::filesystem::path(path).parent_path();
  if (!parent.empty() && !std::filesystem::is_directory(parent)) {
    throw Error(path + ": directory " + parent.string() + " does not exist");
  }
  Assimp::Exporter exporter;
  if (exporter.Export(out.get(), exporterId(format), path) != AI_SUCCESS) {
    throw Error(path + ": assimp could not write " + exportFormatName(format) + ": " +
                exporter.GetErrorString());
  }
}

}  // namespace fmp::generator
