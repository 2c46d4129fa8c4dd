#include "fastdds_log.hpp"

#include <fastdds/dds/log/Log.hpp>
#include <fastdds/dds/log/StdoutErrConsumer.hpp>
#include <memory>

namespace xvert::hil::observer {

void FastDdsLogToStderr() {
  namespace fl = eprosima::fastdds::dds;
  fl::Log::ClearConsumers();
  auto to_stderr = std::make_unique<fl::StdoutErrConsumer>();
  to_stderr->stderr_threshold(fl::Log::Kind::Info);
  fl::Log::RegisterConsumer(std::move(to_stderr));
}

}  // namespace xvert::hil::observer
