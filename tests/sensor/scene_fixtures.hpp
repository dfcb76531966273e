#pragma once
// Shared by the scene tests: a scene object built from primitives in one line.

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "fovea/sensor/scene.hpp"

namespace fovea::sensor::testing {

/// Object `id` named "object <id>", made of `primitives`, moving or not (ground truth).
inline SceneObject object(std::int16_t id, std::vector<Primitive> primitives,
                          bool moving = false) {
  SceneObject o;
  o.name = "object " + std::to_string(id);
  o.id = id;
  o.moving = moving;
  o.primitives = std::move(primitives);
  return o;
}

}  // namespace fovea::sensor::testing
