#pragma once
// The foxglove.* JSON Schemas, generated into the build from foxglove/schemas/ (copied from
// the @foxglove/schemas npm package that tests/foxglove validates against).
namespace fovea::foxglove::detail {
extern const char kSchemaSceneUpdate[];
extern const char kSchemaFrameTransform[];
extern const char kSchemaRawImage[];
}  // namespace fovea::foxglove::detail
