// The server side of YARP ports: accept loops that serve each connection on its own thread, and
// ports that hand incoming data to a handler and stream published data to their readers.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <list>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "robot/bottle.h"
#include "robot/carrier.h"
#include "robot/name_client.h"
#include "robot/socket.h"

namespace vorbench::robot {

// Connections one port (or the name server) serves at once; more are accepted and closed at
// once. A YARP port has a handful of peers (the yarp backend opens one per port, YARP tools one
// each); 64 leaves room for many tools while bounding threads and memory.
constexpr int kDefaultMaxConnectionsPerPort = 64;
// Connections served at once by every pool of this process (each has a thread, its stack and a
// 16 KB receive chunk): `vorbench serve` has 5 to 7 ports and the name server.
constexpr int kMaxConnectionsPerProcess = 256;
// A peer that has sent part of a message and then nothing for this long is dropped (a YARP
// sender writes a message in one go; an idle connection between messages is kept).
constexpr double kDefaultIdleTimeoutS = 5.0;
// One whole message must arrive within this long (a peer trickling bytes is dropped): 10 s is
// 3 MB/s for the 32 MB per-message cap, where loopback and a LAN move a head command in
// microseconds and a camera frame in milliseconds.
constexpr double kDefaultMessageTimeoutS = 10.0;

// What a server lets its peers hold: connections, and the time they may take over a message.
struct ConnectionLimits {
  int max_connections = kDefaultMaxConnectionsPerPort;
  double idle_timeout_s = kDefaultIdleTimeoutS;
  double message_timeout_s = kDefaultMessageTimeoutS;
  ReceiveTimeouts receive_timeouts() const { return {idle_timeout_s, message_timeout_s}; }
};

// Accepts connections on a listener and runs `handler` for each on its own thread. Handlers
// must return soon after `stopping` turns true (poll the socket in short slices). Past
// max_connections (or kMaxConnectionsPerProcess over the process) a connection is closed as
// soon as it is accepted.
class ConnectionPool {
 public:
  using Handler = std::function<void(Socket socket, const std::atomic<bool>& stopping)>;

  ConnectionPool() = default;
  ~ConnectionPool() { stop(); }
  ConnectionPool(const ConnectionPool&) = delete;
  ConnectionPool& operator=(const ConnectionPool&) = delete;

  void start(Listener listener, Handler handler,
             int max_connections = kDefaultMaxConnectionsPerPort);
  // Runs `body` on a thread owned by this pool (e.g. an outgoing connection); false when the
  // pool is stopping (then `body` does not run).
  bool spawn(std::function<void(const std::atomic<bool>& stopping)> body);
  void stop();
  int port() const { return port_; }
  bool running() const { return running_; }
  // Connections being served, and those closed at once for being past a limit.
  int connections() const { return active_; }
  long refused() const { return refused_; }

 private:
  struct Worker {
    std::thread thread;
    std::atomic<bool> done{false};
  };
  void reap();

  Listener listener_;
  Handler handler_;
  std::thread accept_thread_;
  std::list<std::unique_ptr<Worker>> workers_;
  std::mutex mutex_;
  std::atomic<bool> stopping_{false};
  bool running_ = false;
  int port_ = 0;
  int max_connections_ = kDefaultMaxConnectionsPerPort;
  std::atomic<int> active_{0};
  std::atomic<long> refused_{0};
  std::atomic<long> ended_with_error_{0};
};

// Reads the next message of `connection`, waiting in short slices until one arrives or
// `stopping` turns true (then returns nothing).
std::optional<Message> receive_unless_stopping(Connection& connection,
                                               const std::atomic<bool>& stopping);

struct PortServerOptions {
  std::string name;                // e.g. "/icub/head/rpc:i"
  std::string host = "127.0.0.1";  // where to listen
  WireLimits limits;
  ConnectionLimits connection_limits;
  double io_timeout_s = 1.0;  // per write / ack to a reader before it is dropped
  // Finds a port by name (for admin `[add] /dst` requests); may be empty.
  std::function<std::optional<Contact>(const std::string&)> resolve;
};

// A YARP port offered by this process.
class PortServer {
 public:
  // Called for each data message with its decoded bottle; the result is sent back when the
  // sender wants a reply.
  using DataHandler = std::function<List(const List& request, const Message& message)>;

  PortServer(PortServerOptions options, DataHandler on_data);
  ~PortServer() { stop(); }
  PortServer(const PortServer&) = delete;
  PortServer& operator=(const PortServer&) = delete;

  void start();  // listens on an ephemeral port
  void stop();
  const std::string& name() const { return options_.name; }
  int port() const { return pool_.port(); }
  Contact contact() const { return {options_.name, options_.host, port(), "tcp"}; }

  // Streams `body` with `envelope` to every reader; a slow reader misses older messages, as a
  // YARP port's readers do.
  void publish(std::string body, const Envelope& envelope);
  int reader_count() const { return readers_; }
  // The port's connections as YARP's port admin lists them: (peer port, carrier).
  struct Peer {
    std::string name;
    std::string carrier;
  };
  std::vector<Peer> outputs() const;
  std::vector<Peer> inputs() const;
  int connections() const { return pool_.connections(); }
  long refused_connections() const { return pool_.refused(); }

 private:
  void serve(Socket socket, const std::atomic<bool>& stopping);
  void serve_text(Socket& socket, bool acks, const std::atomic<bool>& stopping);
  struct Output {
    Peer peer;
    bool removed = false;
  };
  void stream_to(Connection& connection, const std::atomic<bool>& stopping, const Peer& peer);
  List admin(const List& request);
  // `*` on the text carrier (what `yarp ping` asks): the port, its outputs and inputs.
  std::string describe() const;
  // Tracks an input connection for as long as the returned handle lives.
  std::shared_ptr<void> note_input(std::string peer, std::string carrier);
  // Connects to the named port (resolved through options_.resolve) and streams to it.
  List add_output(std::string target);

  PortServerOptions options_;
  DataHandler on_data_;
  ConnectionPool pool_;
  mutable std::mutex out_mutex_;
  std::condition_variable out_cv_;
  std::string latest_body_;
  Envelope latest_envelope_;
  std::uint64_t latest_id_ = 0;
  std::atomic<bool> stopping_{false};
  std::atomic<int> readers_{0};
  std::list<std::shared_ptr<Output>> outputs_;  // guarded by out_mutex_
  mutable std::mutex in_mutex_;
  std::list<Peer> inputs_;
};

}  // namespace vorbench::robot
