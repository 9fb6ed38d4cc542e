// The guard on a GigE Vision stream socket: packets from anyone but the camera, and GVSP packets that
// Aravis would misread, are dropped by the kernel before Aravis's stream thread sees them (issue 14).
//
// Why: Aravis 0.8 reads the stream (without its packet socket, which headtrack does not use: camera.cpp)
// from a UDP socket bound to the interface and never connected, and checks no source: any host that can
// reach the port feeds it. And it sizes a frame's packet table from the packet itself: a trailer with
// the extended-ID bit and a large packet id (100 bytes from anywhere) made it allocate 33 GB and abort
// the process (GLib-ERROR, SIGTRAP). Aravis has a source filter only on its packet socket. So headtrack
// finds the stream socket among its descriptors (by the local port Aravis reports) and attaches a
// classic BPF filter to it, locked (SO_LOCK_FILTER), before acquisition starts. The filter accepts a
// datagram only if
//   - its source address is the camera's (and its source port the camera's stream source port, where the
//     camera reports one: GevSCSP; Aravis's fake camera reports none);
//   - it holds a whole GVSP header (8 bytes) without the extended-ID bit (headtrack never enables
//     extended ids; with them Aravis reads 64-bit frame and 32-bit packet ids);
//   - its content is a leader, a payload or a trailer (no multipart, H.264, GenDC, all-in, ...): a
//     leader must say "image" (payload type 1; a multipart leader's part sizes size the table too);
//   - its packet id is at most the last one a frame of the stream's buffer size can have (the trailer's
//     id + 1 is the table's size).
// What it drops the kernel counts as the socket's drops (SO_MEMINFO), with the datagrams dropped for want
// of room in its receive buffer: the end report gives them per camera as "packets refused".
//
// The control channel the same way: Aravis reads GVCP acknowledgements from an unconnected socket and
// takes a PENDING_ACK from anyone, whatever its packet id, as a reason to wait up to 65 s more: one
// datagram per command would stall every register access (and the heartbeat). Its socket is the one
// arv_camera_new adds (found by the sockets before and after, under one lock for every socket Aravis
// makes here: control_socket_lock()); its guard takes only datagrams from the camera's address and GVCP
// port 3956.
#pragma once

#include <netinet/in.h>

#include <cstdint>
#include <mutex>
#include <vector>

struct sock_filter;

namespace headtrack::capture {

struct StreamGuard {
  in_addr_t camera_address = 0;  // network byte order
  uint16_t camera_port = 0;      // host order; 0: any source port
  uint32_t max_packet_id = 0;    // the last packet id a frame may have
};

// The last packet id of a frame of `payload_bytes` in GVSP packets of `packet_size` bytes (IP and UDP
// headers included, as GevSCPSPacketSize counts them): leader 0, payloads 1..n, trailer n + 1.
uint32_t last_packet_id(size_t payload_bytes, uint32_t packet_size);

// The classic BPF program of the guard (tested on a plain UDP socket: tests/capture/test_stream_guard.cpp).
std::vector<sock_filter> stream_guard_program(const StreamGuard& guard);

// Attaches the guard to socket `fd` and locks it there; throws CameraError on failure.
void attach_stream_guard(int fd, const StreamGuard& guard);

// The guard of a control socket: from `camera_address` port 3956 only.
std::vector<sock_filter> control_guard_program(in_addr_t camera_address);
void attach_control_guard(int fd, in_addr_t camera_address);

// This process's unconnected IPv4 UDP sockets.
struct UdpSocket {
  int fd;
  in_addr_t address;  // bound to; network order
  uint16_t port;      // host order
  unsigned long inode;
};
std::vector<UdpSocket> unconnected_udp_sockets();

// The unconnected UDP socket of this process bound to local_address:port (network order address, host
// order port), or -1.
int find_udp_socket(in_addr_t local_address, uint16_t port);

// The datagrams the kernel dropped at socket `fd` (its filter's refusals and those that found its
// receive buffer full), or 0 if it cannot tell.
int64_t socket_drops(int fd);

// Held while Aravis makes sockets here (opening a camera, creating a stream), so that the sockets one
// open adds are its own.
std::mutex& control_socket_lock();

}  // namespace headtrack::capture
