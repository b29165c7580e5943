// Umbrella header of tofpipe::transport.
#pragma once

#include "tofpipe/transport/chunk_info.hpp"
#include "tofpipe/transport/discovery.hpp"
#include "tofpipe/transport/error.hpp"
#include "tofpipe/transport/message.hpp"
#include "tofpipe/transport/publisher.hpp"
#include "tofpipe/transport/roudi.hpp"
#include "tofpipe/transport/roudi_config.hpp"
#include "tofpipe/transport/runtime.hpp"
#include "tofpipe/transport/shared_memory.hpp"
#include "tofpipe/transport/subscriber.hpp"
#include "tofpipe/transport/topic.hpp"
#include "tofpipe/transport/untyped_subscriber.hpp"
