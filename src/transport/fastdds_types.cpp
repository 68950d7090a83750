#include "fastdds_types.hpp"

#include <cstring>

#include <fastcdr/Cdr.h>
#include <fastcdr/FastBuffer.h>
#include <fastcdr/exceptions/BadParamException.h>
#include <fastcdr/exceptions/Exception.h>
#include <fastdds/rtps/common/SerializedPayload.h>

namespace pamctl::transport::detail {
namespace {

namespace cdr = eprosima::fastcdr;

void write(cdr::Cdr& c, const SensorSample& m) {
  c.serialize(m.stamp_ns);
  c.serialize(m.seq);
  c.serialize(m.pressure_kpa);
  c.serialize(m.fiber);
  c.serialize(m.load_n);
  c.serialize(m.length_mm);
}
void read(cdr::Cdr& c, SensorSample& m) {
  c.deserialize(m.stamp_ns);
  c.deserialize(m.seq);
  c.deserialize(m.pressure_kpa);
  c.deserialize(m.fiber);
  c.deserialize(m.load_n);
  c.deserialize(m.length_mm);
}

void write(cdr::Cdr& c, const PressureCommand& m) {
  c.serialize(m.stamp_ns);
  c.serialize(m.seq);
  c.serialize(m.pressure_kpa);
}
void read(cdr::Cdr& c, PressureCommand& m) {
  c.deserialize(m.stamp_ns);
  c.deserialize(m.seq);
  c.deserialize(m.pressure_kpa);
}

void write(cdr::Cdr& c, const LengthEstimate& m) {
  c.serialize(m.stamp_ns);
  c.serialize(m.seq);
  c.serialize(m.length_mm);
  c.serialize(static_cast<std::uint8_t>(m.status));
}
void read(cdr::Cdr& c, LengthEstimate& m) {
  c.deserialize(m.stamp_ns);
  c.deserialize(m.seq);
  c.deserialize(m.length_mm);
  std::uint8_t s = 0;
  c.deserialize(s);
  m.status = static_cast<Status>(s);
}

void write(cdr::Cdr& c, const LengthReference& m) {
  c.serialize(m.stamp_ns);
  c.serialize(m.length_mm);
}
void read(cdr::Cdr& c, LengthReference& m) {
  c.deserialize(m.stamp_ns);
  c.deserialize(m.length_mm);
}

// A CDR string is a uint32 length that counts the terminating NUL, then the characters and
// the NUL. Read and written by hand into the fixed buffer, so that no std::string is made.
void write(cdr::Cdr& c, const NodeStatus& m) {
  c.serialize(m.stamp_ns);
  c.serialize(static_cast<std::uint8_t>(m.state));
  const std::string_view text = m.message();
  c.serialize(static_cast<std::uint32_t>(text.size() + 1));
  c.serializeArray(text.data(), text.size());
  c.serialize('\0');
}
void read(cdr::Cdr& c, NodeStatus& m) {
  c.deserialize(m.stamp_ns);
  std::uint8_t s = 0;
  c.deserialize(s);
  m.state = static_cast<NodeState>(s);
  std::uint32_t length = 0;
  c.deserialize(length);
  if (length == 0 || length > NodeStatus::kMaxMessage + 1)
    throw cdr::exception::BadParamException("NodeStatus.message longer than string<255>");
  c.deserializeArray(m.text.data(), length);
  m.text[length - 1] = '\0';
}

}  // namespace

std::uint32_t cdr_size(const SensorSample&) noexcept { return max_cdr_size<SensorSample>(); }
std::uint32_t cdr_size(const PressureCommand&) noexcept { return max_cdr_size<PressureCommand>(); }
std::uint32_t cdr_size(const LengthEstimate&) noexcept { return max_cdr_size<LengthEstimate>(); }
std::uint32_t cdr_size(const LengthReference&) noexcept { return max_cdr_size<LengthReference>(); }
std::uint32_t cdr_size(const NodeStatus& m) noexcept {
  return 8 + 1 + 3 + 4 + static_cast<std::uint32_t>(m.message().size()) + 1;
}

template <class Msg>
MessageType<Msg>::MessageType(const std::string& name) {
  setName(name.c_str());
  // Room for the encapsulation header and a possible 4-byte submessage alignment.
  m_typeSize = max_cdr_size<Msg>() + 4 + 4;
  m_isGetKeyDefined = false;
}

template <class Msg>
bool MessageType<Msg>::serialize(void* data,
                                 eprosima::fastrtps::rtps::SerializedPayload_t* payload) {
  const auto* msg = static_cast<const Msg*>(data);
  cdr::FastBuffer buffer(reinterpret_cast<char*>(payload->data), payload->max_size);
  cdr::Cdr ser(buffer, cdr::Cdr::DEFAULT_ENDIAN, cdr::Cdr::DDS_CDR);
  payload->encapsulation = ser.endianness() == cdr::Cdr::BIG_ENDIANNESS ? CDR_BE : CDR_LE;
  try {
    ser.serialize_encapsulation();
    write(ser, *msg);
  } catch (const cdr::exception::Exception&) {
    return false;
  }
  payload->length = static_cast<std::uint32_t>(ser.getSerializedDataLength());
  return true;
}

template <class Msg>
bool MessageType<Msg>::deserialize(eprosima::fastrtps::rtps::SerializedPayload_t* payload,
                                   void* data) {
  auto* msg = static_cast<Msg*>(data);
  cdr::FastBuffer buffer(reinterpret_cast<char*>(payload->data), payload->length);
  cdr::Cdr deser(buffer, cdr::Cdr::DEFAULT_ENDIAN, cdr::Cdr::DDS_CDR);
  try {
    deser.read_encapsulation();
    payload->encapsulation = deser.endianness() == cdr::Cdr::BIG_ENDIANNESS ? CDR_BE : CDR_LE;
    read(deser, *msg);
  } catch (const cdr::exception::Exception&) {
    return false;
  }
  return true;
}

template <class Msg>
std::function<std::uint32_t()> MessageType<Msg>::getSerializedSizeProvider(void* data) {
  return [data]() -> std::uint32_t { return cdr_size(*static_cast<const Msg*>(data)) + 4; };
}

template class MessageType<SensorSample>;
template class MessageType<PressureCommand>;
template class MessageType<LengthEstimate>;
template class MessageType<LengthReference>;
template class MessageType<NodeStatus>;

}  // namespace pamctl::transport::detail
