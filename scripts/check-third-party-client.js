#!/usr/bin/env node
// Third-party client check (issue 5): flies `alight sim-ardrone` with an unmodified AR.Drone 2.0
// client library, felixge's node-ar-drone (npm package "ar-drone"). Not part of `make test`;
// see docs/third-party-client.md for the set-up and the recorded result.
//
//   cd /tmp/ardrone-client && npm install ar-drone
//   alight sim-ardrone --bind 127.0.0.1 &
//   NODE_PATH=/tmp/ardrone-client/node_modules node scripts/check-third-party-client.js \
//       [--ip 127.0.0.1] [--png-dir DIR] [--no-fly] [--full]
//
// What it checks, through the library's own code only:
//  1. navdata (client.on('navdata')): packets with the demo option parse (the library verifies
//     the checksum and throws on a mismatch), sequence numbers rise, battery and control state;
//  2. video (client.getVideoStream() through the library's PaVEParser): PaVE frames with the
//     H.264 codec, increasing frame numbers, IDR frames carrying SPS (NAL 7) + PPS (NAL 8) + IDR
//     slice (NAL 5), P frames carrying non-IDR slices (NAL 1);
//  3. decoding: client.getPngStream() (spawns the ffmpeg binary) delivers PNG images, written to
//     --png-dir when given;
//  4. configuration with the ack handshake: client.config('video:video_channel', '1') calls
//     back without an ACK timeout;
//  5. flight (unless --no-fly): client.takeoff() reaches 'hovering', client.land() 'landed';
//  6. with --full: general:navdata_demo FALSE (200 Hz full navdata) parses too, with the time
//     and phys measures options.
// Prints one JSON summary line; exit status 0 when every check passed.
'use strict';

const fs = require('fs');
const path = require('path');
const arDrone = require('ar-drone');
const PaVEParser = require('ar-drone/lib/video/PaVEParser');

const args = process.argv.slice(2);
const opt = (name, def) => {
  const i = args.indexOf(name);
  return i >= 0 && i + 1 < args.length ? args[i + 1] : def;
};
const ip = opt('--ip', '127.0.0.1');
const pngDir = opt('--png-dir', null);
const fly = !args.includes('--no-fly');
const full = args.includes('--full');
const timeoutMs = Number(opt('--timeout-ms', '40000'));

const result = {
  ip,
  navdata: { packets: 0, with_demo: 0, errors: [], sequence_rising: true, last_sequence: 0,
             battery_percent: null, control_states: [], full_mode_requested: full,
             with_time: 0, with_phys_measures: 0 },
  video: { frames: 0, codec_h264: true, header_sizes: [], frame_types: {}, idr_with_sps_pps: 0,
           p_with_slice: 0, frame_numbers_rising: true, width: null, height: null, errors: [] },
  png: { images: 0, first_bytes_ok: false, error: null },
  config: { video_channel_acked: null },
  flight: { attempted: fly, hovering: false, landed_after: false },
  passed: false,
};

// H.264 Annex B NAL unit types in an access unit.
function nalTypes(buf) {
  const types = [];
  for (let i = 0; i + 3 < buf.length; i++) {
    if (buf[i] === 0 && buf[i + 1] === 0 && buf[i + 2] === 1) {
      types.push(buf[i + 3] & 0x1f);
      i += 3;
    }
  }
  return types;
}

const client = arDrone.createClient({ ip, frameRate: 5 });
if (full) client.config('general:navdata_demo', 'FALSE');
client.on('error', (err) => {
  if (result.navdata.errors.length < 5) result.navdata.errors.push(String(err.message || err));
});

client.on('navdata', (nd) => {
  result.navdata.packets++;
  if (nd.sequenceNumber <= result.navdata.last_sequence) result.navdata.sequence_rising = false;
  result.navdata.last_sequence = nd.sequenceNumber;
  if (nd.time !== undefined && !(nd.time instanceof Error)) result.navdata.with_time++;
  if (nd.physMeasures && !(nd.physMeasures instanceof Error)) result.navdata.with_phys_measures++;
  if (nd.demo) {
    result.navdata.with_demo++;
    result.navdata.battery_percent = nd.demo.batteryPercentage;
    const cs = nd.demo.controlState;
    const seen = result.navdata.control_states;
    if (seen[seen.length - 1] !== cs) seen.push(cs);
  }
});

// Raw video through the library's PaVE parser.
const video = client.getVideoStream();
const parser = new PaVEParser();
let lastFrameNumber = -1;
parser.on('data', (f) => {
  const v = result.video;
  v.frames++;
  if (f.video_codec !== 4) v.codec_h264 = false;
  if (!v.header_sizes.includes(f.header_size)) v.header_sizes.push(f.header_size);
  v.frame_types[f.frame_type] = (v.frame_types[f.frame_type] || 0) + 1;
  if (f.frame_number <= lastFrameNumber) v.frame_numbers_rising = false;
  lastFrameNumber = f.frame_number;
  v.width = f.display_width;
  v.height = f.display_height;
  const types = nalTypes(f.payload);
  if (f.frame_type === 1 && types.includes(7) && types.includes(8) && types.includes(5))
    v.idr_with_sps_pps++;
  if (f.frame_type === 3 && types.includes(1)) v.p_with_slice++;
});
parser.on('error', (err) => {
  if (result.video.errors.length < 5) result.video.errors.push(String(err.message || err));
});
video.on('data', (buf) => parser.write(buf));
video.on('error', (err) => {
  if (result.video.errors.length < 5) result.video.errors.push(String(err.message || err));
});

// Decoded pictures (ffmpeg through the library's PngEncoder).
const pngs = client.getPngStream();
pngs.on('data', (png) => {
  result.png.images++;
  if (png.length > 8 && png.readUInt32BE(0) === 0x89504e47) result.png.first_bytes_ok = true;
  if (pngDir && result.png.images <= 5) {
    fs.mkdirSync(pngDir, { recursive: true });
    fs.writeFileSync(path.join(pngDir, `frame_${result.png.images}.png`), png);
  }
});
pngs.on('error', (err) => { result.png.error = String(err.message || err); });

function finish() {
  const n = result.navdata, v = result.video;
  const flightOk = !fly || (result.flight.hovering && result.flight.landed_after);
  const fullOk = !full || (n.with_time > 200 && n.with_phys_measures > 200);
  result.passed = n.with_demo > 20 && n.sequence_rising && n.errors.length === 0 &&
      v.frames > 20 && v.codec_h264 && v.frame_numbers_rising && v.idr_with_sps_pps > 0 &&
      v.p_with_slice > 0 && v.errors.length === 0 && result.png.images > 0 &&
      result.png.first_bytes_ok && result.config.video_channel_acked === true && flightOk && fullOk;
  console.log(JSON.stringify(result));
  process.exit(result.passed ? 0 : 1);
}
setTimeout(finish, timeoutMs);

// Sequence: watch for 4 s, switch to the bottom camera (CONFIG + ack), fly, land, finish.
setTimeout(() => {
  client.config('video:video_channel', '1', (err) => {
    result.config.video_channel_acked = !err;
    if (!fly) return setTimeout(finish, 2000);
    client.takeoff(() => {
      result.flight.hovering = true;
      setTimeout(() => {
        client.land(() => {
          result.flight.landed_after = true;
          setTimeout(finish, 1000);
        });
      }, 2000);
    });
  });
}, 4000);
