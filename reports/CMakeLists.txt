# The report writers: Table 2 and the label-free table (Markdown), the eval JSON, Figures 4
# and 5 (gnuplot as a child process; images drawn with fovea::viz, written with imgcodecs).
fovea_add_module(NAME reports
  PUBLIC_DEPS fovea::eval nlohmann_json::nlohmann_json
  PRIVATE_DEPS fovea::viz opencv_imgcodecs)
