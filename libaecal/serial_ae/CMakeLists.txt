# aecal::serial_ae: the AE board on a serial port (POSIX termios + poll; no third-party code).
# The line parser is pure (bytes in, readings and counts out) so it is unit-tested and fuzzed
# without a device; the sensor adds the file descriptor, deadlines and hot-plug handling.
aecal_module(NAME serial_ae
  SOURCES src/line_parser.cpp src/serial_ae_sensor.cpp
  PUBLIC_DEPS aecal::core
  PRIVATE_DEPS Threads::Threads fmt::fmt)
