#pragma once
// The operator console's page and its assets (firmware/web/), compiled into the binary at build
// time (cmake/Snake3EmbedWeb.cmake writes web_assets.cpp), so a browser needs no internet.
#include <cstddef>
#include <string_view>

namespace snake3::app {

struct WebAsset {
  std::string_view path;  // URL path: "/" for the page, "/assets/<file>" for the rest
  std::string_view type;  // Content-Type
  const unsigned char* data;
  std::size_t size;
};

[[nodiscard]] std::size_t web_asset_count();
[[nodiscard]] const WebAsset& web_asset(std::size_t i);
[[nodiscard]] const WebAsset* find_web_asset(std::string_view path);

}  // namespace snake3::app
