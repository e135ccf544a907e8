"""A tar1090 / dump1090-fa stand-in for `vfrcas serve --aircraft-json`: an HTTP server whose
`/data/aircraft.json` is a new snapshot at every request (readsb's fields: hex, flight, lat,
lon, alt_baro, alt_geom, gs, track, baro_rate, category, seen, seen_pos, type) of a head-on
encounter: the ownship 3C6444 flying north at 97 kt (50 m/s) at 3000 ft, and 4840D6 2500 m
ahead flying south at 97 kt at 3000 ft; with a TIS-B track file (`~` address) far away, an
aircraft on the ground and one with a bad field. Positions are updated every 0.5 s (so some
requests see a position already served, which must not be taken twice). Answers alternate
between a Content-Length body and a chunked one; any other path is a 404.

usage: aircraft_json_server.py SECONDS

Prints the port it listens on (127.0.0.1) on the first line, serves for SECONDS, then prints
the number of requests served.
"""

import json
import math
import sys
import threading
import time
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer

seconds = float(sys.argv[1])
lat0, lon0 = 48.0, 2.0
m_per_deg = 111_195.0
start = time.time()
requests = 0


def snapshot():
    now = time.time()
    # Positions as the receiver last heard them: every 0.5 s.
    t_pos = math.floor((now - start) * 2.0) / 2.0
    seen_pos = round(now - (start + t_pos), 1)
    own_north = 50.0 * t_pos
    intruder_north = 2500.0 - 50.0 * t_pos
    common = {"alt_baro": 3000, "alt_geom": 3100, "gs": 97.2, "baro_rate": 0,
              "category": "A1", "seen": 0.1, "seen_pos": seen_pos, "type": "adsb_icao",
              "lon": lon0, "rssi": -18.2, "messages": 100}
    return {
        "now": round(now, 1),
        "messages": 1000 + requests,
        "aircraft": [
            dict(common, hex="3c6444", flight="OWN1    ", track=0.0,
                 lat=lat0 + own_north / m_per_deg),
            dict(common, hex="4840d6", flight="KLM1023 ", track=180.0,
                 lat=lat0 + intruder_north / m_per_deg),
            {"hex": "~2d4e1f", "type": "tisb_trackfile", "alt_baro": 9000, "gs": 200,
             "track": 90, "lat": lat0 + 0.5, "lon": lon0 + 0.5, "seen": 1.0, "seen_pos": 1.0},
            {"hex": "3c4b26", "alt_baro": "ground", "gs": 3, "track": 45, "lat": lat0 - 0.2,
             "lon": lon0, "seen": 0.3, "seen_pos": 0.3, "type": "adsb_icao"},
            {"hex": "3c4b27", "alt_baro": 2000, "lat": "not a number", "lon": lon0,
             "seen": 0.3},
        ],
    }


class Handler(BaseHTTPRequestHandler):
    protocol_version = "HTTP/1.1"

    def do_GET(self):
        global requests
        if self.path != "/data/aircraft.json":
            body = b"not found"
            self.send_response(404)
            self.send_header("Content-Length", str(len(body)))
            self.end_headers()
            self.wfile.write(body)
            return
        requests += 1
        body = json.dumps(snapshot()).encode()
        self.send_response(200)
        self.send_header("Content-Type", "application/json")
        if requests % 2:
            self.send_header("Content-Length", str(len(body)))
            self.end_headers()
            self.wfile.write(body)
        else:
            self.send_header("Transfer-Encoding", "chunked")
            self.end_headers()
            for i in range(0, len(body), 300):
                piece = body[i:i + 300]
                self.wfile.write(b"%x\r\n%s\r\n" % (len(piece), piece))
            self.wfile.write(b"0\r\n\r\n")
        self.close_connection = True

    def log_message(self, *args):
        pass


server = ThreadingHTTPServer(("127.0.0.1", 0), Handler)
print(server.server_address[1], flush=True)
threading.Thread(target=server.serve_forever, daemon=True).start()
time.sleep(seconds)
server.shutdown()
print(requests, flush=True)
