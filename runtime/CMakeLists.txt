# The network runtime: `fovea sensor` (src/sensor/), `fovea node` (src/node/) and `fovea client`
# (src/client/) over TCP links (src/link/) on Boost.Asio, header-only, the Asio Beast needs too
# (fovea::net, viewer, foxglove): one flavour in the whole program.
find_package(nlohmann_json 3 REQUIRED)
find_package(Boost 1.74 REQUIRED)
fovea_add_module(NAME runtime PUBLIC_DEPS fovea::protocol fovea::loop fovea::io
  PRIVATE_DEPS fovea::net Boost::headers Threads::Threads nlohmann_json::nlohmann_json)
