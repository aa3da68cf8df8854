#include "robot/port_server.h"

#include <chrono>
#include <cstdio>

namespace vorbench::robot {
namespace {

std::atomic<int> g_process_connections{0};

bool take_process_slot() {
  int n = g_process_connections.load();
  do {
    if (n >= kMaxConnectionsPerProcess) return false;
  } while (!g_process_connections.compare_exchange_weak(n, n + 1));
  return true;
}

}  // namespace

void ConnectionPool::start(Listener listener, Handler handler, int max_connections) {
  listener_ = std::move(listener);
  handler_ = std::move(handler);
  max_connections_ = max_connections;
  port_ = listener_.port();
  stopping_ = false;
  running_ = true;
  accept_thread_ = std::thread([this] {
    while (!stopping_) {
      std::optional<Socket> sock;
      try {
        sock = listener_.accept(0.05);
      } catch (const std::exception&) {
        break;
      }
      reap();
      if (!sock) continue;
      if (active_ >= max_connections_ || !take_process_slot()) {
        // Past a limit: closed at once, before a thread or a buffer is spent on it. Said once
        // per burst, not once per connection.
        if (refused_++ % 1000 == 0) {
          std::fprintf(stderr,
                       "vorbench robot: port %d: connection limit reached (%d on this port, %d "
                       "in the process); closing new connections (%ld so far)\n",
                       port_, max_connections_, kMaxConnectionsPerProcess, refused_.load());
        }
        sock->close();
        continue;
      }
      ++active_;
      auto shared = std::make_shared<Socket>(std::move(*sock));
      const bool spawned = spawn([this, shared](const std::atomic<bool>& stopping) {
        struct Release {
          std::atomic<int>& active;
          ~Release() {
            --active;
            --g_process_connections;
          }
        } release{active_};
        handler_(std::move(*shared), stopping);
      });
      if (!spawned) {
        --active_;
        --g_process_connections;
      }
    }
  });
}

bool ConnectionPool::spawn(std::function<void(const std::atomic<bool>& stopping)> body) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (stopping_) return false;
  auto worker = std::make_unique<Worker>();
  Worker* w = worker.get();
  w->thread = std::thread([this, w, body = std::move(body)] {
    try {
      body(stopping_);
    } catch (const ConnectionError&) {
      // the peer went away: normal for ports
    } catch (const std::exception& e) {
      // Malformed input from a peer; said for the first few, then every 1000th, so that a
      // peer cannot flood the log.
      const long n = ++ended_with_error_;
      if (n <= 10 || n % 1000 == 0) {
        std::fprintf(stderr, "vorbench robot: connection ended: %s%s\n", e.what(),
                     n == 10 ? " (further ones are counted, not shown)" : "");
      }
    }
    w->done = true;
  });
  workers_.push_back(std::move(worker));
  return true;
}

void ConnectionPool::reap() {
  std::lock_guard<std::mutex> lock(mutex_);
  for (auto it = workers_.begin(); it != workers_.end();) {
    if ((*it)->done) {
      (*it)->thread.join();
      it = workers_.erase(it);
    } else {
      ++it;
    }
  }
}

void ConnectionPool::stop() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
  }
  if (accept_thread_.joinable()) accept_thread_.join();
  std::list<std::unique_ptr<Worker>> workers;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    workers.swap(workers_);
  }
  for (auto& w : workers) w->thread.join();
  listener_.close();
  running_ = false;
}

std::optional<Message> receive_unless_stopping(Connection& connection,
                                               const std::atomic<bool>& stopping) {
  while (!stopping) {
    if (connection.socket().wait_readable(0.05)) return connection.receive();
  }
  return std::nullopt;
}

PortServer::PortServer(PortServerOptions options, DataHandler on_data)
    : options_(std::move(options)), on_data_(std::move(on_data)) {}

void PortServer::start() {
  stopping_ = false;
  pool_.start(
      Listener::bind(options_.host, 0),
      [this](Socket socket, const std::atomic<bool>& stopping) {
        serve(std::move(socket), stopping);
      },
      options_.connection_limits.max_connections);
}

void PortServer::stop() {
  {
    std::lock_guard<std::mutex> lock(out_mutex_);
    stopping_ = true;
  }
  out_cv_.notify_all();
  pool_.stop();
}

void PortServer::publish(std::string body, const Envelope& envelope) {
  {
    std::lock_guard<std::mutex> lock(out_mutex_);
    latest_body_ = std::move(body);
    latest_envelope_ = envelope;
    ++latest_id_;
  }
  out_cv_.notify_all();
}

void PortServer::serve(Socket socket, const std::atomic<bool>& stopping) {
  socket.set_io_timeout(options_.io_timeout_s);
  char first8[8];
  if (!socket.wait_readable(options_.io_timeout_s)) return;
  socket.read_exact(first8, 8);
  const std::string_view head(first8, 8);
  if (head == "CONNECT " || head == "CONNACK ") {
    serve_text(socket, head == "CONNACK ", stopping);
    return;
  }
  Connection connection = Connection::accept(std::move(socket), head, port(), options_.limits);
  connection.set_receive_timeouts(options_.connection_limits.receive_timeouts());
  const auto input = note_input(connection.peer_name(), connection.acks() ? "tcp" : "fast_tcp");
  while (auto message = receive_unless_stopping(connection, stopping)) {
    switch (message->key) {
      case 'd':
      case 'D': {
        const List request = decode_bottle(message->body, options_.limits);
        List reply = on_data_ ? on_data_(request, *message) : List{};
        if (message->reply_wanted()) connection.send_reply(reply);
        connection.send_ack();
        break;
      }
      case 'a': {
        const List request = decode_bottle(message->body, options_.limits);
        connection.send_reply(admin(request));
        connection.send_ack();
        break;
      }
      case 'r':
        // The reader asked to turn this connection around: stream our output to it.
        connection.send_ack();
        stream_to(connection, stopping,
                  {connection.peer_name(), connection.acks() ? "tcp" : "fast_tcp"});
        return;
      case 'q':
        return;
      case '/':
        // The older text form of "send your output to this port".
        add_output(message->command_text);
        connection.send_ack();
        break;
      default:
        connection.send_ack();
        break;
    }
  }
}

namespace {

// One line of the text carrier, without its line end; nothing when `stopping` turned true
// before it began.
std::optional<std::string> read_line(Socket& socket, const std::atomic<bool>& stopping,
                                     std::size_t max_bytes, const ConnectionLimits& limits) {
  while (!socket.wait_readable(0.05)) {
    if (stopping) return std::nullopt;
  }
  std::string pushed;
  SocketSource source(socket, pushed, limits.receive_timeouts());
  std::string line;
  char c = 0;
  for (;;) {
    source.read(&c, 1);
    if (c == '\n') break;
    if (line.size() >= max_bytes) throw WireError("text carrier line longer than the cap");
    line += c;
  }
  if (!line.empty() && line.back() == '\r') line.pop_back();
  return line;
}

}  // namespace

void PortServer::serve_text(Socket& socket, bool acks, const std::atomic<bool>& stopping) {
  // `CONNECT /name` (CONNACK: with acks) -> `Welcome /name`; then `d` + a bottle line per
  // message, answered by the reply bottle's text (and `<ACK>`); `q` quits.
  const std::size_t cap = options_.limits.max_text_bytes;
  const ConnectionLimits& limits = options_.connection_limits;
  const auto name = read_line(socket, stopping, cap, limits);
  if (!name) return;
  const auto input = note_input(*name, acks ? "text_ack" : "text");
  socket.write_all("Welcome " + *name + "\r\n");
  while (auto line = read_line(socket, stopping, cap, limits)) {
    if (line->empty()) continue;
    const char key = (*line)[0];
    if (key == 'q') return;
    if (key == '*') {
      socket.write_all(describe());
      if (acks) socket.write_all("<ACK>\r\n");
      continue;
    }
    if (key == '/') {
      add_output(*line);
      continue;
    }
    if (key != 'd' && key != 'D' && key != 'a') continue;
    const auto body = read_line(socket, stopping, cap, limits);
    if (!body) return;
    const List request = parse_text(*body, options_.limits);
    List reply;
    if (key == 'a') {
      reply = admin(request);
    } else {
      Message message;
      message.key = key;
      reply = on_data_ ? on_data_(request, message) : List{};
    }
    if (key != 'D') socket.write_all(to_text(reply) + "\r\n");
    if (acks) socket.write_all("<ACK>\r\n");
  }
}

void PortServer::stream_to(Connection& connection, const std::atomic<bool>& stopping,
                           const Peer& peer) {
  ++readers_;
  std::uint64_t sent_id;
  auto output = std::make_shared<Output>();
  output->peer = peer;
  {
    std::lock_guard<std::mutex> lock(out_mutex_);
    sent_id = latest_id_;
    outputs_.push_back(output);
  }
  struct Unlist {
    PortServer& port;
    std::shared_ptr<Output> output;
    ~Unlist() {
      std::lock_guard<std::mutex> lock(port.out_mutex_);
      port.outputs_.remove(output);
    }
  } unlist{*this, output};
  try {
    for (;;) {
      std::string body;
      Envelope envelope;
      {
        std::unique_lock<std::mutex> lock(out_mutex_);
        out_cv_.wait_for(lock, std::chrono::milliseconds(50), [&] {
          return stopping_ || stopping || output->removed || latest_id_ != sent_id;
        });
        // Removed (`yarp disconnect`): the connection closes and the stream stops.
        if (stopping_ || stopping || output->removed) break;
        if (latest_id_ == sent_id) continue;
        body = latest_body_;
        envelope = latest_envelope_;
        sent_id = latest_id_;
      }
      connection.send('D', body, &envelope);
      connection.expect_ack();
    }
  } catch (...) {
    --readers_;
    throw;
  }
  --readers_;
}

List PortServer::add_output(std::string target) {
  std::string carrier = "tcp";
  if (const auto at = target.find("://"); at != std::string::npos) {
    carrier = target.substr(0, at);
    target = target.substr(at + 3);  // "tcp://r" names port "r" over tcp
  }
  if (!target.empty() && target[0] != '/') target = "/" + target;
  // Only what is implemented: a udp, mcast, text or shmem request is refused, not served
  // as tcp behind the requester's back.
  if (carrier != "tcp" && carrier != "fast_tcp") {
    return {Value::int32(-1),
            Value::string("Carrier " + carrier + " is not supported by " + options_.name +
                          " (vorbench serves tcp and fast_tcp); connect " + target + " with tcp")};
  }
  std::optional<Contact> contact;
  if (options_.resolve) contact = options_.resolve(target);
  if (!contact) return {Value::int32(-1), Value::string("Cannot find port " + target)};
  const Contact dst = *contact;
  const bool acks = carrier == "tcp";
  pool_.spawn([this, dst, acks, carrier, target](const std::atomic<bool>& stopping) {
    Connection c = Connection::open(dst.address(), options_.name, acks, options_.io_timeout_s,
                                    options_.limits);
    // Listed under the name it was asked for (the peer's header names its own side).
    stream_to(c, stopping, {target, carrier});
  });
  return {Value::int32(0),
          Value::string("Added connection from " + options_.name + " to " + target)};
}

List PortServer::admin(const List& request) {
  auto word = [&](std::size_t i) -> std::string {
    if (i >= request.size()) return "";
    const Value& v = request[i];
    if (v.type == ValueType::kVocab) return vocab_name(static_cast<std::int32_t>(v.integer));
    if (v.is_string()) return v.bytes;
    return "";
  };
  const std::string cmd = word(0);
  if (cmd == "add" && request.size() >= 2) return add_output(word(1));
  if (cmd == "del" && request.size() >= 2) {
    // `yarp disconnect SRC DST`: the outputs to DST end.
    std::string target = word(1);
    if (const auto at = target.find("://"); at != std::string::npos) target = target.substr(at + 3);
    int removed = 0;
    {
      std::lock_guard<std::mutex> lock(out_mutex_);
      for (auto& o : outputs_) {
        if (o->peer.name == target && !o->removed) {
          o->removed = true;
          ++removed;
        }
      }
    }
    out_cv_.notify_all();
    if (removed == 0) {
      return {Value::int32(-1),
              Value::string("Could not find an outgoing connection to " + target)};
    }
    return {Value::int32(0),
            Value::string("Removed connection from " + options_.name + " to " + target)};
  }
  if (cmd == "list" && word(1) == "out") {
    // [list] [out]: the peers; [list] [out] /dst: (from) (to) (carrier) of that output.
    List out;
    for (const Peer& p : outputs()) {
      if (request.size() >= 3) {
        if (p.name != word(2)) continue;
        return {Value::of_list({Value::string("from"), Value::string(options_.name)}),
                Value::of_list({Value::string("to"), Value::string(p.name)}),
                Value::of_list({Value::string("carrier"), Value::string(p.carrier)})};
      }
      out.push_back(Value::string(p.name));
    }
    return out;
  }
  if (cmd == "list" && word(1) == "in") {
    List in;
    for (const Peer& p : inputs()) in.push_back(Value::string(p.name));
    return in;
  }
  return {Value::int32(-1), Value::string("admin command not understood: " + to_text(request))};
}

std::vector<PortServer::Peer> PortServer::outputs() const {
  std::lock_guard<std::mutex> lock(out_mutex_);
  std::vector<Peer> out;
  for (const auto& o : outputs_) {
    if (!o->removed) out.push_back(o->peer);
  }
  return out;
}

std::vector<PortServer::Peer> PortServer::inputs() const {
  std::lock_guard<std::mutex> lock(in_mutex_);
  return {inputs_.begin(), inputs_.end()};
}

std::shared_ptr<void> PortServer::note_input(std::string peer, std::string carrier) {
  std::list<Peer>::iterator it;
  {
    std::lock_guard<std::mutex> lock(in_mutex_);
    it = inputs_.insert(inputs_.end(), Peer{std::move(peer), std::move(carrier)});
  }
  return std::shared_ptr<void>(nullptr, [this, it](void*) {
    std::lock_guard<std::mutex> lock(in_mutex_);
    inputs_.erase(it);
  });
}

std::string PortServer::describe() const {
  // As a YARP port answers `*` (the text `yarp ping` prints).
  const Contact c = contact();
  std::string text = "This is \"" + options_.name + "\" at \"tcp://" + c.host + ":" +
                     std::to_string(c.port) + "/\"\r\n";
  const std::vector<Peer> outs = outputs();
  if (outs.empty()) text += "There are no outgoing connections\r\n";
  for (const Peer& p : outs) {
    text += "There is an output connection from \"" + options_.name + "\" to \"" + p.name +
            "\" using " + p.carrier + "\r\n";
  }
  const std::vector<Peer> ins = inputs();
  if (ins.empty()) text += "There are no incoming connections\r\n";
  for (const Peer& p : ins) {
    text += "There is an input connection from \"" + p.name + "\" to \"" + options_.name +
            "\" using " + p.carrier + "\r\n";
  }
  return text;
}

}  // namespace vorbench::robot
