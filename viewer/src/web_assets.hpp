#pragma once
// The page's files, embedded at build time (viewer/cmake/embed_web.cmake writes
// web_assets_data.cpp from viewer/web/*).

#include <optional>
#include <string_view>

namespace fovea::viewer::detail {

struct WebAsset {
  std::string_view content;
  std::string_view content_type;
};

/// The embedded file for a request target ("/" is index.html); nullopt for anything else.
/// Query strings are ignored ("/app.js?v=1" is app.js).
std::optional<WebAsset> find_web_asset(std::string_view target);

}  // namespace fovea::viewer::detail
