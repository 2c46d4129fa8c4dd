# The flight controller's side of one FC-link exchange (include/xvert/fc/
# exchange.hpp): the portable flight code behind the wire protocol, shared
# by the sketch, the cycle probe, the processor-in-the-loop image and the
# emulator. Header-only and portable, as both libraries it joins. Added by
# the top level after drivers/ (xvert_link).
add_library(xvert_fc_exchange INTERFACE)
target_include_directories(xvert_fc_exchange INTERFACE include)
target_link_libraries(xvert_fc_exchange INTERFACE xvert_ctrl xvert_link)
