# Metrics and their summaries (metrics.cpp needs OpenCV core only, through fovea::core), and
# the runner that runs the loop over a source and scores it (hence fovea::loop). The writers
# of tables, JSON and figures are in report/.
fovea_add_module(NAME eval PUBLIC_DEPS fovea::core fovea::loop)
