# The Cortex-M0+ cross-compilation flags of the firmware probes, shared by
# scripts/firmware_size.sh (flash and RAM) and scripts/firmware_cycles.sh
# (compute time), so that both measure the same code. Sourced; needs ROOT.
# The Arduino sketch is built by arduino-cli with the core's own flags
# (also -Os for the Nano 33 IoT).
FW_CXXFLAGS=(-mcpu=cortex-m0plus -mthumb -Os -fno-exceptions -fno-rtti -std=c++20
             -ffunction-sections -fdata-sections
             -Wall -Wextra -Wdouble-promotion -Werror
             -I"$ROOT/controllers/include" -I"$ROOT/drivers/include" -I"$ROOT/controllers/exchange/include")
FW_LD_SCRIPT="$ROOT/controllers/firmware/samd21g18a.ld"
FW_LDFLAGS=(-mcpu=cortex-m0plus -mthumb -specs=nano.specs -specs=nosys.specs
            -Wl,--gc-sections -nostartfiles -T"$FW_LD_SCRIPT")
FW_LIBS=(-lm)
