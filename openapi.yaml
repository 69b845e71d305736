openapi: 3.0.3
info:
  title: glory-server
  version: 0.1.0
  description: |
    Computes, caches and serves exact Lorenz–Mie lookup tables for fog and cloud droplets.

    Tables are content-addressed: a table's id is the SHA-256 of the canonical form of the request
    that defines it (format/SPEC.md §5), so a table never changes and any replica that shares the
    store serves what any other computed.

    Every error is an RFC 9457 `application/problem+json` document. A problem about a request
    field carries `pointer` (a JSON pointer into the request body) and, where there is one,
    `allowed` (the accepted range or values). A refusal on cost carries `estimate` and `limit`.

    Every request is bounded before it reaches a route: a URI of at most 8192 bytes (414), a
    request line and header fields of at most 65536 bytes and 100 fields (431), both problems
    with `limit`. A connection that has not sent a whole request head within the server's
    header-read timeout (10 s by default), idle kept-alive ones included, is closed without an
    answer.
  license:
    name: MIT OR Apache-2.0
paths:
  /v1/luts:
    get:
      operationId: listLuts
      summary: The tables held, a page at a time, in id order.
      description: |
        The tables of the store and those held only in this replica's memory (the store refused
        their write: `stored` is false), ordered by id. A page holds at most `limit` tables;
        `next` is the URL of the following page (null on the last), whose `cursor` is opaque to
        clients. Each table comes with its key (the `key` of its JSON view, `GET /v1/luts/{id}`)
        and the length of its file in bytes. A table in the store only is read and decoded for
        its key, so a page costs at most `limit` decodes; one that fails to decode is left out.
        An unknown, repeated or malformed parameter is a 400 problem whose `pointer` names it
        (`/limit`); a `limit` out of range is a 422 problem with `pointer` and `allowed`.
      parameters:
        - name: limit
          in: query
          required: false
          description: Tables per page, 100 unless given.
          schema:
            type: integer
            minimum: 1
            maximum: 1000
            default: 100
        - name: cursor
          in: query
          required: false
          description: Where the page starts, from the `next` link of an earlier page.
          schema:
            type: string
            pattern: '^[0-9a-f]{64}$'
      responses:
        '200':
          description: One page of tables.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/LutList'
        '400':
          $ref: '#/components/responses/Problem'
        '408':
          $ref: '#/components/responses/Problem'
        '414':
          $ref: '#/components/responses/Problem'
        '422':
          $ref: '#/components/responses/Problem'
        '431':
          $ref: '#/components/responses/Problem'
        '503':
          $ref: '#/components/responses/Unavailable'
    post:
      operationId: createLut
      summary: Get a table, computing it unless it is already cached.
      security:
        - {}
        - bearerAuth: []
      description: |
        A cached table answers 200 at once. Otherwise the request's cost is estimated before any
        work; over the configured budget it is refused with 422. A table estimated to take at
        most about two seconds is computed while the request waits (200); a longer one starts a
        job and answers 202 with the job's URL. Identical concurrent requests share one
        computation.

        The 200 body is the table file (`application/vnd.glory.lut`, format/SPEC.md) unless
        `Accept` prefers `application/json`, which gives the inspect view. `Glory-Stored: false`
        says that the table was computed but the store did not take it.

        When the server is configured with a token (`--auth-token`, `GLORY_AUTH_TOKEN`), this
        operation needs `Authorization: Bearer <token>`: without it, or with another token, 401
        (a problem, with `WWW-Authenticate: Bearer realm="glory"`). In public mode (`--public`)
        without a token configured, a table that is not cached is refused with 403
        (`urn:glory:problem:public-mode`): such a server computes nothing. Every GET of what
        exists stays public. Token or not, a computation this request would start is charged to the
        client's budget of estimated compute-seconds per window (by address; the token's holders
        share one): past it, 429 with `Retry-After` and a problem of type
        `urn:glory:problem:rate-limited` with `estimate`, `limit` and `unit: seconds`. A table
        whose estimated peak memory is over the server's compute memory budget is 422
        (`unit: bytes`). An `Accept` that names neither representation (nor a wildcard) is 406.

        **A table family** (`LutFamilyRequest`: `family` instead of `distribution`, as
        `glory lut build --family-reff-um` takes it): gamma droplets over an r_eff range, one grid
        per v_eff, bisected until linear interpolation between neighbours is within
        `interpolation_tolerance`. It is one content-addressed object: its 200 body is its
        manifest (`FamilyManifest`, the command line's `family.json`), and `GET /v1/luts/{id}` of
        its id answers the same. Its members are the tables the single requests
        `gamma:reff_um=R,veff=V` with the same other fields make: a member held already is not
        computed again, and a single request for a member later finds it. Its cost is checked
        before any work: every planned member (both ends and the first midpoint of each v_eff)
        against the per-table limit (422), and the family as one request against the admission
        policy above, charged its most (65 members a v_eff at the largest planned member's
        estimate; what its members did not cost is given back once it is built). A family whose
        most is within the inline limit answers 200; a longer one 202 with its job,
        `/v1/jobs/{id}`, the family's id. The manifest's only representation is JSON: an `Accept`
        without `application/json` (or a wildcard over it) is 406.
      requestBody:
        required: true
        content:
          application/json:
            schema:
              oneOf:
                - $ref: '#/components/schemas/LutRequest'
                - $ref: '#/components/schemas/LutFamilyRequest'
            example:
              distribution: gamma:reff_um=10,veff=0.1
              wavelengths_nm: 380:780:41
              angles_deg: 150:180:601
              index: water
              temperature_c: 10
              tolerance: 0.001
              precision: f32
      responses:
        '200':
          description: The table.
          headers:
            Location:
              description: The table's URL, `/v1/luts/{id}`.
              schema:
                type: string
            ETag:
              description: The table's id, quoted.
              schema:
                type: string
            Glory-Stored:
              $ref: '#/components/headers/GloryStored'
          content:
            application/vnd.glory.lut:
              schema:
                type: string
                format: binary
            application/json:
              schema:
                oneOf:
                  - $ref: '#/components/schemas/LutView'
                  - $ref: '#/components/schemas/FamilyManifest'
        '202':
          description: The table is being computed; poll the job.
          headers:
            Location:
              description: The job's URL, `/v1/jobs/{job}`.
              schema:
                type: string
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/JobAccepted'
        '400':
          $ref: '#/components/responses/Problem'
        '401':
          $ref: '#/components/responses/Problem'
        '403':
          $ref: '#/components/responses/Problem'
        '406':
          $ref: '#/components/responses/Problem'
        '408':
          $ref: '#/components/responses/Problem'
        '409':
          $ref: '#/components/responses/Problem'
        '413':
          $ref: '#/components/responses/Problem'
        '422':
          $ref: '#/components/responses/Problem'
        '429':
          $ref: '#/components/responses/Unavailable'
        '414':
          $ref: '#/components/responses/Problem'
        '431':
          $ref: '#/components/responses/Problem'
        '503':
          $ref: '#/components/responses/Unavailable'
  /v1/luts/{id}:
    parameters:
      - $ref: '#/components/parameters/TableId'
    get:
      operationId: getLut
      summary: A stored table, or a table family's manifest.
      description: |
        The table file by default, the inspect view when `Accept` prefers `application/json`.
        The id of a table family (`POST /v1/luts` with `family`) gives its manifest
        (`FamilyManifest`, `application/json` only, `ETag` `"<id>.json"`) once it is built.
        Tables never change: `ETag` is the id and the response may be cached for a year.
        `If-None-Match` answers 304 only for a table that is held and verified: a stored entry
        that fails its checks is removed, and the answer is 404. The file honours one byte range
        (`Range: bytes=A-B`, `A-` or `-N`: 206 with `Content-Range`; 416 past the end); several
        ranges, or an `If-Range` that is not the table's tag, give the whole file. An `Accept`
        that names neither representation (nor a wildcard) is 406.
      parameters:
        - $ref: '#/components/parameters/IfNoneMatch'
        - name: Range
          in: header
          required: false
          description: One byte range of the table file, e.g. `bytes=0-1023`.
          schema:
            type: string
        - name: If-Range
          in: header
          required: false
          description: The table's `ETag`; another tag makes a `Range` request answer the whole file.
          schema:
            type: string
      responses:
        '200':
          description: The table.
          headers:
            Accept-Ranges:
              description: '`bytes` for the table file.'
              schema:
                type: string
            ETag:
              description: The table's id, quoted (`"<id>.json"` for the JSON view).
              schema:
                type: string
            Cache-Control:
              description: '`public, max-age=31536000, immutable`'
              schema:
                type: string
            Glory-Stored:
              $ref: '#/components/headers/GloryStored'
          content:
            application/vnd.glory.lut:
              schema:
                type: string
                format: binary
            application/json:
              schema:
                oneOf:
                  - $ref: '#/components/schemas/LutView'
                  - $ref: '#/components/schemas/FamilyManifest'
        '206':
          description: One byte range of the table file.
          headers:
            Content-Range:
              description: '`bytes A-B/LENGTH`'
              schema:
                type: string
          content:
            application/vnd.glory.lut:
              schema:
                type: string
                format: binary
        '304':
          description: The client's copy is current.
        '404':
          $ref: '#/components/responses/Problem'
        '406':
          $ref: '#/components/responses/Problem'
        '408':
          $ref: '#/components/responses/Problem'
        '414':
          $ref: '#/components/responses/Problem'
        '416':
          $ref: '#/components/responses/Problem'
        '431':
          $ref: '#/components/responses/Problem'
        '503':
          $ref: '#/components/responses/Unavailable'
    head:
      operationId: headLut
      summary: The headers of GET /v1/luts/{id}, without the body.
      parameters:
        - $ref: '#/components/parameters/IfNoneMatch'
      responses:
        '200':
          description: The table exists; `Content-Length` is that of the GET's body in the same representation.
          headers:
            ETag:
              description: The table's id, quoted.
              schema:
                type: string
            Glory-Stored:
              $ref: '#/components/headers/GloryStored'
        '304':
          description: The client's copy is current.
        '404':
          description: No table has this id.
        '406':
          description: The `Accept` header names neither the table file nor its JSON view.
        '408':
          description: The request took longer than the configured timeout.
        '414':
          description: The URI is longer than 8192 bytes.
        '431':
          description: The request line and header fields take more than 65536 bytes, or there are more than 100 of them.
        '503':
          description: The store is unavailable.
  /v1/jobs/{job}:
    parameters:
      - name: job
        in: path
        required: true
        description: |
          The job's id, which is the id of the table it computes (64 lowercase hex digits): a
          client that knows the table id knows its job's URL.
        schema:
          type: string
    get:
      operationId: getJob
      summary: The state of a computation started by POST /v1/luts (a table or a table family) or a picture.
      description: |
        Every replica on the same store answers for every job, while it runs (from the job's
        record in the store, which the computing replica renews) and after (`done` once the
        table is stored; `failed` or `cancelled` records are kept). `fraction` is the share of
        the work done by the builder's own counts; `eta_seconds` the time left at the measured
        rate (before any progress: the estimate less the time elapsed, at least 1 s). Polling a
        job counts as interest in it: a job nobody waits for or polls is cancelled after the
        server's grace period (60 s by default). A job whose computing replica died is taken
        over by another replica once its lease expires (15 s by default), polls included.
      responses:
        '200':
          description: The job's state.
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/JobStatus'
        '404':
          $ref: '#/components/responses/Problem'
        '408':
          $ref: '#/components/responses/Problem'
        '414':
          $ref: '#/components/responses/Problem'
        '431':
          $ref: '#/components/responses/Problem'
        '503':
          $ref: '#/components/responses/Problem'
    delete:
      operationId: cancelJob
      summary: Cancel a computation.
      security:
        - {}
        - bearerAuth: []
      description: |
        Allowed to whoever may start one (the bearer token, when the server has one). The
        computing replica stops at its next progress report (at most one group of two
        wavelengths); the job's state then becomes `cancelled`, and requests waiting for the
        table get a 409 problem of type `urn:glory:problem:cancelled`. Any replica takes the
        request: one that does not compute the table leaves a cancel mark in the store, which the
        computing replica reads when it renews its lease.
      responses:
        '202':
          description: Cancellation requested; the job as it is now.
          content:
            application/json:
              schema:
                allOf:
                  - $ref: '#/components/schemas/JobStatus'
                  - type: object
                    required: [cancel_requested]
                    properties:
                      cancel_requested:
                        type: boolean
        '401':
          $ref: '#/components/responses/Problem'
        '404':
          $ref: '#/components/responses/Problem'
        '408':
          $ref: '#/components/responses/Problem'
        '409':
          $ref: '#/components/responses/Problem'
        '414':
          $ref: '#/components/responses/Problem'
        '431':
          $ref: '#/components/responses/Problem'
        '503':
          $ref: '#/components/responses/Problem'
  /v1/render.png:
    get:
      operationId: renderPicture
      summary: A picture of the glory for a parameter set (PNG).
      description: |
        The parameters are those of `glory render`, with the CLI's meanings; every one is
        optional and the preset fills in the rest. The droplet table the scene needs (its angles
        follow the field of view) comes from the same caches and computation as `POST /v1/luts`.
        When that table is not ready and is estimated to take longer than the server's inline
        limit (about two seconds), its computation starts and the answer is 503 with
        `Retry-After` and a problem of type `urn:glory:problem:computing` carrying `job` (the
        job's URL), `fraction` and `eta_seconds`: retry then. Pictures larger than the server's
        pixel budget (4 Mpx by default) are refused with 422 (`estimate`, `limit`, `unit`
        pixels). A parameter that is unknown or does not parse is a 400 problem whose `pointer`
        names it (`/width`); one out of range is a 422 problem with `pointer` and `allowed`.

        A rendered picture is kept in memory. `ETag` is the SHA-256 of the renderer's version,
        the table's id and the canonical form of the parameters, so equal pictures share a tag
        however the query is written, the response is immutable, and `If-None-Match` answers
        304. A query asked before (its parameters in any order) is answered from memory without
        planning.

        A picture whose table is not cached starts a computation, under the same policy as
        `POST /v1/luts`: with a token configured, a request without it may start only what the
        server's anonymous mode allows (by default computations estimated at most two seconds;
        or none), else 401 with `estimate` and `limit` in seconds; in public mode (`--public`)
        nothing is computed for a request without the token (401 with a token configured, 403
        `urn:glory:problem:public-mode` without one); cached pictures are public. Such a
        refusal, and the 503 while the table is computed, carry `preview`: the URL of the
        picture's approximate preview (`GET /v1/preview.png`). Every client's computations are charged to its budget of estimated compute-seconds: 429
        with `Retry-After` past it.
      parameters: &pictureParameters
        - name: preset
          in: query
          description: Scene preset (`fog`, an observer above a fog bank; the page at `/` lists them).
          schema:
            type: string
            default: fog
        - name: sun_elevation_deg
          in: query
          description: Sun elevation above the horizon, degrees.
          schema:
            type: number
            minimum: 0.5
            maximum: 89.5
            default: 15
        - name: sun_azimuth_deg
          in: query
          description: Sun azimuth, degrees east of north (the preset's by default).
          schema:
            type: number
            minimum: 0
            maximum: 360
        - name: place
          in: query
          description: Where the observer stands, `LAT,LON` in degrees (north and east positive); with `local_time` (the emei-* presets have one already).
          schema:
            type: string
        - name: local_time
          in: query
          description: '`YYYY-MM-DDTHH:MM[:SS]+HH:MM`; the sun then follows from the NOAA solar-position algorithm at `place`. Not with `sun_elevation_deg` or `sun_azimuth_deg`.'
          schema:
            type: string
        - name: sun_spectrum
          in: query
          schema:
            type: string
            enum: [etr, blackbody]
            default: etr
        - name: distribution
          in: query
          description: Droplet size distribution as for tables, e.g. `gamma:reff_um=10,veff=0.01` (the preset's by default).
          schema:
            type: string
        - name: second_distribution
          in: query
          description: Droplets of the fog's second region, for presets with two regions (`aircraft`); the preset's by default.
          schema:
            type: string
        - name: visibility_m
          in: query
          description: Meteorological visibility in the fog, m.
          schema:
            type: number
            minimum: 1
            maximum: 1000000
        - name: width
          in: query
          description: Picture width, pixels (width × height at most the server's pixel budget).
          schema:
            type: integer
            minimum: 1
            maximum: 8192
            default: 640
        - name: height
          in: query
          description: Picture height, pixels.
          schema:
            type: integer
            minimum: 1
            maximum: 8192
            default: 480
        - name: fov_deg
          in: query
          description: Horizontal field of view, degrees.
          schema:
            type: number
            minimum: 0.01
            maximum: 170
            default: 40
        - name: wavelengths_nm
          in: query
          description: Wavelengths of the table, nm (`START:STOP:COUNT` or `A,B,C`), within 380–780.
          schema:
            type: string
            default: '380:780:41'
        - name: tolerance
          in: query
          description: Relative accuracy of the table.
          schema:
            type: number
            default: 0.01
        - name: exposure
          in: query
          description: '`auto`, or a positive factor on radiance relative to the sunlight''s white.'
          schema:
            type: string
            default: auto
        - name: bits
          in: query
          description: Bits per channel of the PNG.
          schema:
            type: integer
            enum: [8, 16]
            default: 8
        - name: tone
          in: query
          description: 'How the PNG holds colours brighter than its white: `compress` (hue-preserving highlight compression: a colour whose largest channel passes 0.8 is scaled down as a whole, so a glory core that would clip keeps its hue) or `clip` (each channel clipped at 1, linear below).'
          schema:
            type: string
            enum: [compress, clip]
            default: compress
        - name: white
          in: query
          description: 'The picture''s white: `sunlight` (the sunlight at the fog, reddened by the air: a sunlit cloud is neutral and a low sun''s warmth is removed, for comparing the glory''s colours) or `d65` (daylight: the low sun''s warmth is kept, as a daylight-balanced camera records it).'
          schema:
            type: string
            enum: [sunlight, d65]
            default: sunlight
        - name: polariser_deg
          in: query
          description: 'A linear polariser on the camera: its axis in degrees anticlockwise from the picture''s horizontal, 0 to 180, or `none`. Singly scattered light passes as ½·P11·[1 − DoLP·cos 2(φ − ψ)], φ the azimuth of the pixel''s scattering plane about the antisolar point, ψ the axis; multiply scattered light and the sky as unpolarised (half).'
          schema:
            type: string
            default: none
        - $ref: '#/components/parameters/IfNoneMatch'
      responses:
        '200':
          description: The picture.
          headers:
            ETag:
              description: SHA-256 of the renderer's version, the table id and the canonical parameters, quoted.
              schema:
                type: string
            Glory-Tables:
              description: The id of the picture's table (`id+id` for a fog of two regions), for `GET /v1/luts/{id}`.
              schema:
                type: string
            Cache-Control:
              description: '`public, max-age=31536000, immutable`'
              schema:
                type: string
          content:
            image/png:
              schema:
                type: string
                format: binary
        '304':
          description: The client's copy is current.
        '400':
          $ref: '#/components/responses/Problem'
        '401':
          $ref: '#/components/responses/Problem'
        '403':
          $ref: '#/components/responses/Problem'
        '408':
          $ref: '#/components/responses/Problem'
        '422':
          $ref: '#/components/responses/Problem'
        '429':
          $ref: '#/components/responses/Unavailable'
        '414':
          $ref: '#/components/responses/Problem'
        '431':
          $ref: '#/components/responses/Problem'
        '503':
          $ref: '#/components/responses/Unavailable'
  /v1/preview.png:
    get:
      operationId: previewPicture
      summary: The quickest honest picture for a parameter set (PNG), exact when cached, else approximate.
      description: |
        The parameters are `GET /v1/render.png`'s, checked the same way (400 and 422 naming the
        parameter, the same pixel budget). This route never starts an exact computation, in any
        mode, public included:

        - when the exact picture is cached, or every table it needs is in memory or the store,
          the exact picture (`Glory-Preview: exact`, with its `ETag`);
        - otherwise an **approximate** picture: each table that is not cached is replaced by a
          quick approximation inside its measured domain (docs/approximations.md): van de
          Hulst's backscatter form where every angle is within 10° of backscatter, the size
          parameters 30–250 and the index water-like; else the exact engine at 6 wavelengths
          (interpolated with the angle scaled by λ) and a radius tolerance of 0.1. Each is
          estimated first and refused beyond the server's preview limit (`--preview-seconds`,
          2 s): 422 `urn:glory:problem:no-preview`, naming why each method was not used. The
          answer says `Glory-Preview: approximate` and each table's method, has no `ETag` and
          is `Cache-Control: no-store`; neither it nor its tables are kept or stored, so
          nothing approximate is ever served as a table or as the exact picture.

        Each approximate table is charged the preview limit against the client's budget of
        compute-seconds (429 with `Retry-After` past it).
      parameters: *pictureParameters
      responses:
        '200':
          description: The picture, exact or approximate as `Glory-Preview` says.
          headers:
            Glory-Preview:
              description: '`exact` (the picture `GET /v1/render.png` gives) or `approximate`.'
              schema:
                type: string
                enum: [exact, approximate]
            Glory-Preview-Method:
              description: 'For an approximate picture, how each of its tables was made, in the order of `Glory-Tables`, separated by `; `: `cached` (the exact table), or a method and its setting (`van-de-hulst panel_dx=1`, `exact-wavelengths wavelengths=6,tolerance=0.1`).'
              schema:
                type: string
            Glory-Preview-Estimate-Seconds:
              description: For an approximate picture, the estimated seconds of its approximate tables.
              schema:
                type: number
            Glory-Tables:
              description: 'The ids the exact tables have (`id+id+…`); an approximate picture''s tables are not served under them.'
              schema:
                type: string
            ETag:
              description: The exact picture's tag (absent for an approximate one).
              schema:
                type: string
            Cache-Control:
              description: '`no-store` for an approximate picture; the exact picture''s `public, max-age=31536000, immutable`.'
              schema:
                type: string
          content:
            image/png:
              schema:
                type: string
                format: binary
        '400':
          $ref: '#/components/responses/Problem'
        '408':
          $ref: '#/components/responses/Problem'
        '422':
          $ref: '#/components/responses/Problem'
        '429':
          $ref: '#/components/responses/Unavailable'
        '414':
          $ref: '#/components/responses/Problem'
        '431':
          $ref: '#/components/responses/Problem'
  /:
    get:
      operationId: page
      summary: A page to set a picture's parameters with sliders and see it.
      responses:
        '200':
          description: The page (HTML and JavaScript, no external resources).
          content:
            text/html:
              schema:
                type: string
        '414':
          $ref: '#/components/responses/Problem'
        '431':
          $ref: '#/components/responses/Problem'
  /healthz:
    get:
      operationId: healthz
      summary: 'Liveness: the process answers.'
      responses:
        '200':
          description: Alive.
          content:
            text/plain:
              schema:
                type: string
        '414':
          $ref: '#/components/responses/Problem'
        '431':
          $ref: '#/components/responses/Problem'
  /readyz:
    get:
      operationId: readyz
      summary: 'Readiness: ready, degraded (the store is down or refuses writes), or shutting down.'
      description: |
        `200` with `ready` when the store answers and takes writes. `200` with a line starting
        `degraded: store <url> …` that names the store and its error when the store does not
        answer, or its last write failed (a full disk) and a probe write fails too: the service
        still serves the tables it holds in memory and computes new ones locally, so it stays
        in a load balancer's rotation. `503` once shutting down.
      responses:
        '200':
          description: '`ready`, or `degraded: store <url> does not answer: <error>; …`.'
          content:
            text/plain:
              schema:
                type: string
        '414':
          $ref: '#/components/responses/Problem'
        '431':
          $ref: '#/components/responses/Problem'
        '503':
          $ref: '#/components/responses/Unavailable'
  /metrics:
    get:
      operationId: metrics
      summary: Prometheus metrics (OpenMetrics text).
      responses:
        '200':
          description: The metrics.
          content:
            application/openmetrics-text:
              schema:
                type: string
        '414':
          $ref: '#/components/responses/Problem'
        '431':
          $ref: '#/components/responses/Problem'
  /openapi.yaml:
    get:
      operationId: openapi
      summary: This document.
      responses:
        '200':
          description: The OpenAPI document.
          content:
            application/yaml:
              schema:
                type: string
        '414':
          $ref: '#/components/responses/Problem'
        '431':
          $ref: '#/components/responses/Problem'
components:
  headers:
    GloryStored:
      description: |
        `true` when the table is in the shared store; `false` when this replica computed it and
        the store refused the write (a full disk, a store that is down): the table is served
        from this replica's memory only, any other replica would compute it again, and the
        failure is logged and counted in `glory_tables_not_stored_total`.
      schema:
        type: string
        enum: ['true', 'false']
  parameters:
    TableId:
      name: id
      in: path
      required: true
      description: 64 lowercase hex digits, the SHA-256 of the table's canonical key.
      schema:
        type: string
        pattern: '^[0-9a-f]{64}$'
    IfNoneMatch:
      name: If-None-Match
      in: header
      required: false
      schema:
        type: string
  securitySchemes:
    bearerAuth:
      type: http
      scheme: bearer
      description: |
        Optional: only when the server is started with `--auth-token` (`GLORY_AUTH_TOKEN`), and
        only for the computing operation (`POST /v1/luts`). Send it over TLS (terminated at the
        load balancer).
  responses:
    Problem:
      description: An RFC 9457 problem.
      content:
        application/problem+json:
          schema:
            $ref: '#/components/schemas/Problem'
    Unavailable:
      description: Busy or unavailable; try again after `Retry-After` seconds.
      headers:
        Retry-After:
          description: Seconds to wait before retrying.
          schema:
            type: integer
      content:
        application/problem+json:
          schema:
            $ref: '#/components/schemas/Problem'
  schemas:
    Grid:
      description: '`"start:stop:count"` (both ends included), `"a,b,c"`, or a list of numbers, strictly increasing.'
      oneOf:
        - type: string
        - type: array
          minItems: 1
          items:
            type: number
    Distribution:
      description: |
        The droplet size distribution: a string as the CLI writes it (`gamma:reff_um=10,veff=0.1`,
        `gamma:rc_um=R,alpha=A`, `modgamma:rc_um=R,alpha=A,gamma=G`, `lognormal:rg_um=R,sigma_g=S`,
        `lognormal:reff_um=R,veff=V`, `mono:r_um=R`, `preset:NAME`; not the CLI's `@FILE.json`),
        or the table key's structured form (format/SPEC.md §7.1), tagged by `kind`. Radii in µm.
        A structured object that is not one of these is a 422 whose `detail` names the missing,
        unknown or mistyped field.
      oneOf:
        - type: string
        - $ref: '#/components/schemas/GammaDistribution'
        - $ref: '#/components/schemas/ModifiedGammaDistribution'
        - $ref: '#/components/schemas/LogNormalDistribution'
        - $ref: '#/components/schemas/MonoDistribution'
        - $ref: '#/components/schemas/MixtureDistribution'
    GammaDistribution:
      description: Hansen & Travis gamma distribution, truncated to [rmin_um, rmax_um].
      type: object
      additionalProperties: false
      required: [kind, reff_um, veff, rmin_um, rmax_um]
      properties:
        kind:
          type: string
          enum: [gamma]
        reff_um:
          type: number
          minimum: 0
          exclusiveMinimum: true
        veff:
          type: number
          minimum: 0
          exclusiveMinimum: true
        rmin_um:
          type: number
          minimum: 0
          exclusiveMinimum: true
        rmax_um:
          type: number
          minimum: 0
          exclusiveMinimum: true
    ModifiedGammaDistribution:
      description: Deirmendjian's modified gamma distribution (rc_um the mode radius), truncated to [rmin_um, rmax_um].
      type: object
      additionalProperties: false
      required: [kind, rc_um, alpha, gamma, rmin_um, rmax_um]
      properties:
        kind:
          type: string
          enum: [modified_gamma]
        rc_um:
          type: number
          minimum: 0
          exclusiveMinimum: true
        alpha:
          type: number
          minimum: 0
          exclusiveMinimum: true
        gamma:
          type: number
          minimum: 0
          exclusiveMinimum: true
        rmin_um:
          type: number
          minimum: 0
          exclusiveMinimum: true
        rmax_um:
          type: number
          minimum: 0
          exclusiveMinimum: true
    LogNormalDistribution:
      description: A sum of log-normal modes (relative weights), truncated to [rmin_um, rmax_um].
      type: object
      additionalProperties: false
      required: [kind, modes, rmin_um, rmax_um]
      properties:
        kind:
          type: string
          enum: [log_normal]
        modes:
          type: array
          minItems: 1
          items:
            type: object
            additionalProperties: false
            required: [weight, rg_um, sigma_g]
            properties:
              weight:
                type: number
                minimum: 0
              rg_um:
                description: Median radius.
                type: number
                minimum: 0
                exclusiveMinimum: true
              sigma_g:
                description: Geometric standard deviation.
                type: number
                minimum: 1
                exclusiveMinimum: true
        rmin_um:
          type: number
          minimum: 0
          exclusiveMinimum: true
        rmax_um:
          type: number
          minimum: 0
          exclusiveMinimum: true
    MonoDistribution:
      description: Droplets all of one radius.
      type: object
      additionalProperties: false
      required: [kind, r_um]
      properties:
        kind:
          type: string
          enum: [mono]
        r_um:
          type: number
          minimum: 0
          exclusiveMinimum: true
    MixtureDistribution:
      description: A weighted sum of distributions (relative weights, each normalised to one droplet); mixtures nest at most 8 deep.
      type: object
      additionalProperties: false
      required: [kind, components]
      properties:
        kind:
          type: string
          enum: [mixture]
        components:
          type: array
          minItems: 1
          items:
            type: object
            additionalProperties: false
            required: [weight, distribution]
            properties:
              weight:
                type: number
                minimum: 0
              distribution:
                $ref: '#/components/schemas/Distribution'
    Index:
      description: 'The droplets'' refractive index: `"water"` (the default), `"RE+IMi"` such as `"1.333+1e-8i"`, or structured, `{"kind": "constant", "re": 1.33, "im": 0}` or `{"kind": "water", "temperature_c": 10}`.'
      oneOf:
        - type: string
        - type: object
          additionalProperties: false
          required: [kind, re, im]
          properties:
            kind:
              type: string
              enum: [constant]
            re:
              type: number
              minimum: 0
              exclusiveMinimum: true
            im:
              type: number
              minimum: 0
        - type: object
          additionalProperties: false
          required: [kind, temperature_c]
          properties:
            kind:
              type: string
              enum: [water]
            temperature_c:
              type: number
    LutRequest:
      description: |
        Each key at most once: a body that gives a key twice (at any depth) is a 422 whose
        `pointer` names it.
      type: object
      additionalProperties: false
      required: [distribution, wavelengths_nm, angles_deg]
      properties:
        distribution:
          $ref: '#/components/schemas/Distribution'
        wavelengths_nm:
          $ref: '#/components/schemas/Grid'
        angles_deg:
          $ref: '#/components/schemas/Grid'
        index:
          $ref: '#/components/schemas/Index'
        temperature_c:
          description: Water temperature for `index` `"water"` (10 °C by default). Refused beside a structured index, which carries its own.
          type: number
        medium_index:
          description: Real refractive index of the surrounding medium (default 1).
          type: number
        tolerance:
          description: Requested relative accuracy.
          type: number
        precision:
          type: string
          enum: [f32, f64]
    LutFamilyRequest:
      description: |
        A table family: the fields of a table request without `distribution`, and `family`.
        Every member is the table request `gamma:reff_um=R,veff=V` with these other fields.
        Each key at most once.
      type: object
      additionalProperties: false
      required: [family, wavelengths_nm, angles_deg]
      properties:
        family:
          $ref: '#/components/schemas/LutFamily'
        wavelengths_nm:
          $ref: '#/components/schemas/Grid'
        angles_deg:
          $ref: '#/components/schemas/Grid'
        index:
          $ref: '#/components/schemas/Index'
        temperature_c:
          type: number
        medium_index:
          type: number
        tolerance:
          type: number
        precision:
          type: string
          enum: [f32, f64]
    LutFamily:
      description: |
        The grid of a family, as the command line's `--family-reff-um`, `--family-veff` and
        `--interpolation-tolerance` give it. A value out of range is a 422 whose `pointer` names
        it (`/family/reff_um`, `/family/veff/1`, `/family/interpolation_tolerance`) and whose
        `allowed` gives the range.
      type: object
      additionalProperties: false
      required: [reff_um]
      properties:
        reff_um:
          description: 'The r_eff range, µm: `[MIN, MAX]` or `"MIN:MAX"`, within 0.5 to 100, MAX above MIN.'
          oneOf:
            - type: string
            - type: array
              minItems: 2
              maxItems: 2
              items:
                type: number
        veff:
          description: The v_eff of each grid (1 to 8; `0.1` by default), a list, a number or `"A,B"`.
          oneOf:
            - type: string
            - type: number
            - type: array
              minItems: 1
              maxItems: 8
              items:
                type: number
        interpolation_tolerance:
          description: |
            The largest relative error of linear interpolation in r_eff between neighbouring
            members, on the efficiency, the albedo, g and P11 at every wavelength and angle
            (1e-4 to 0.5; 0.01 by default).
          type: number
    FamilyManifest:
      description: 'A table family (`glory-family/1`), its grids and its members'' table ids.'
      type: object
      required: [format, id, interpolation_tolerance, reff_range_um, rows]
      properties:
        format:
          type: string
          enum: [glory-family/1]
        id:
          description: The family's id (64 hex digits), the hash of its canonical request.
          type: string
        interpolation_tolerance:
          type: number
        reff_range_um:
          type: array
          items:
            type: number
        rows:
          description: One grid per v_eff.
          type: array
          items:
            type: object
            required: [veff, reff_um, member_ids, worst_accepted_error]
            properties:
              veff:
                type: number
              reff_um:
                description: The members' r_eff, increasing.
                type: array
                items:
                  type: number
              member_ids:
                description: The members' table ids (`GET /v1/luts/{id}`), in the order of `reff_um`.
                type: array
                items:
                  type: string
              worst_accepted_error:
                description: The largest interpolation error measured at an accepted interval's midpoint.
                type: number
    LutView:
      type: object
      required: [id, key, wavelengths_nm, angles_deg, cext_um2, csca_um2, ssa, g, p11, tolerance, error_estimate]
      properties:
        id:
          type: string
        key:
          type: object
        precision:
          type: string
        wavelengths_nm:
          type: array
          items:
            type: number
        angles_deg:
          type: array
          items:
            type: number
        cext_um2:
          type: array
          items:
            type: number
        csca_um2:
          type: array
          items:
            type: number
        cabs_um2:
          type: array
          items:
            type: number
        ssa:
          type: array
          items:
            type: number
        g:
          type: array
          items:
            type: number
        cback_um2_sr:
          type: array
          items:
            type: number
        p11:
          description: P11 per wavelength (rows) and angle (columns).
          type: array
          items:
            type: array
            items:
              type: number
        dolp:
          type: array
          items:
            type: array
            items:
              type: number
        moments:
          type: object
        tolerance:
          type: number
        error_estimate:
          type: number
    LutList:
      type: object
      required: [items, next]
      properties:
        items:
          type: array
          items:
            type: object
            required: [id, key, bytes, stored]
            properties:
              id:
                type: string
                pattern: '^[0-9a-f]{64}$'
              key:
                description: The table's key, as in its JSON view.
                type: object
              bytes:
                description: The length of the table file.
                type: integer
                minimum: 0
              stored:
                description: 'Whether the store holds it (false: this replica''s memory only).'
                type: boolean
        next:
          description: The URL of the next page, null on the last.
          type: string
          nullable: true
    JobAccepted:
      type: object
      required: [id, job, state]
      properties:
        id:
          description: The id the table will have.
          type: string
        job:
          description: The job's URL.
          type: string
        state:
          type: string
          enum: [queued, running, done, failed, cancelled]
    JobStatus:
      type: object
      required: [id, job, state, fraction, eta_seconds]
      properties:
        id:
          description: The table's id (also the job's).
          type: string
        job:
          description: The job's URL, `/v1/jobs/{id}`.
          type: string
        state:
          type: string
          enum: [queued, running, done, failed, cancelled]
        fraction:
          type: number
          minimum: 0
          maximum: 1
        eta_seconds:
          type: number
          minimum: 0
        table:
          description: The table's URL, once done.
          type: string
        error:
          description: Why the computation failed or was cancelled.
          type: string
    Problem:
      type: object
      required: [type, title, status]
      properties:
        type:
          type: string
        title:
          type: string
        status:
          type: integer
        detail:
          type: string
        instance:
          type: string
        pointer:
          description: JSON pointer to the request field at fault.
          type: string
        allowed:
          description: The accepted range or values of that field.
          type: string
        estimate:
          description: The request's estimated cost (422 on cost).
          type: number
        limit:
          description: The configured limit it exceeds (422 on cost, 413 on the body, 414 on the URI, 431 on the request head).
          type: number
        unit:
          description: The unit of `estimate` and `limit`.
          type: string
        job:
          description: The job computing the table a picture needs (503 `urn:glory:problem:computing`).
          type: string
        table:
          description: The URL that table will have (503 `urn:glory:problem:computing`).
          type: string
        fraction:
          description: Fraction of that job done (503 `urn:glory:problem:computing`).
          type: number
          minimum: 0
          maximum: 1
        eta_seconds:
          description: Seconds that job has left, estimated (503 `urn:glory:problem:computing`).
          type: number
          minimum: 0
        preview:
          description: 'The picture''s approximate preview, `/v1/preview.png?…` (a picture refused for want of the token or in public mode, or whose table is being computed).'
          type: string
        request_id:
          type: string
