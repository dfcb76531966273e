# Network plumbing shared by the servers: listening sockets (the runtime's TCP links, the
# viewer, the Foxglove server) and one WebSocket session on Boost.Beast (header-only; Boost.Asio,
# the one Asio flavour of the program).
find_package(Boost 1.74 REQUIRED)
fovea_add_module(NAME net PUBLIC_DEPS fovea::core Boost::headers Threads::Threads)
