#pragma once
// The page and its assets (services/display/web/), embedded in the binary at build time by
// embed_web.cmake: the display serves them itself and never downloads anything at run time.
#include <span>
#include <string_view>

namespace coteach::display {

struct WebAsset {
  std::string_view path;          ///< URL path, e.g. "/app.js"
  std::string_view content_type;  ///< e.g. "text/javascript; charset=utf-8"
  std::string_view data;
};

/// Every embedded asset (generated web_assets.cpp).
std::span<const WebAsset> web_assets();

}  // namespace coteach::display
