openapi: 3.0.3
info:
  title: lense recognition service
  version: "1"
  description: |
    `lense serve --memory FILE` (cargo feature `serve`): one process keeps an agent's memory
    (and the CNN of its deep members) loaded and answers over HTTP + JSON
    (std-adapter/src/serve/). Recognitions run in parallel; teach, correct, forget and rename
    are serialised, saved atomically under the memory file's lock (the lock `lense teach`
    holds) and answered 200 only once on disk. Every error is a 4xx/5xx with
    `{"error": "..."}` naming the problem; a failed request changes nothing. No request names
    a path on the server. When the service has a token (required to listen beyond loopback),
    every request carries it: `Authorization: Bearer TOKEN`, or `?token=TOKEN` (the page and
    its event stream).
servers:
  - url: http://127.0.0.1:7878
security:
  - {}
  - bearer: []
paths:
  /v1/health:
    get:
      summary: The service is up.
      responses:
        "200":
          description: Up.
          content:
            application/json:
              schema:
                type: object
                properties:
                  status: { type: string, enum: [ok] }
                  service: { type: string, enum: [lense] }
                  version: { type: string }
                  api: { type: integer, enum: [1] }
                  memory_version: { type: integer, description: publications of the memory since start }
  /v1/memory:
    get:
      summary: The memory's members and categories with instance counts per member.
      responses:
        "200":
          description: The summary (no categories while the memory file does not exist).
          content:
            application/json:
              schema: { $ref: "#/components/schemas/Memory" }
  /v1/recognize:
    post:
      summary: Recognise one object cloud.
      description: |
        The body is one PCD or PLY file (PLY when it starts with `ply`). A view denser than
        the descriptors' cost bound is voxel-downsampled first (`downsampled` says how).
        The view is kept as a recent item, to teach it by reference.
      requestBody: { $ref: "#/components/requestBodies/Cloud" }
      responses:
        "200":
          description: The recognition (the fields of `lense recognize --json`) and the item id.
          content:
            application/json:
              schema:
                allOf:
                  - $ref: "#/components/schemas/Recognition"
                  - type: object
                    properties:
                      item: { type: integer }
                      downsampled: { type: string, nullable: true }
        "400": { $ref: "#/components/responses/Error" }
        "413": { $ref: "#/components/responses/Error" }
        "422": { $ref: "#/components/responses/Error" }
  /v1/teach:
    post:
      summary: Teach a category a view (saved before the answer).
      parameters:
        - { $ref: "#/components/parameters/Label" }
        - { $ref: "#/components/parameters/Item" }
        - { $ref: "#/components/parameters/Object" }
      requestBody: { $ref: "#/components/requestBodies/OptionalCloud" }
      responses:
        "200": { $ref: "#/components/responses/Change" }
        "400": { $ref: "#/components/responses/Error" }
        "404": { $ref: "#/components/responses/Error" }
        "413": { $ref: "#/components/responses/Error" }
        "422": { $ref: "#/components/responses/Error" }
        "503": { $ref: "#/components/responses/Error" }
  /v1/correct:
    post:
      summary: Store a view under its true category after a wrong answer (saved before the answer).
      parameters:
        - { $ref: "#/components/parameters/Label" }
        - { $ref: "#/components/parameters/Item" }
        - { $ref: "#/components/parameters/Object" }
      requestBody: { $ref: "#/components/requestBodies/OptionalCloud" }
      responses:
        "200": { $ref: "#/components/responses/Change" }
        "400": { $ref: "#/components/responses/Error" }
        "404": { $ref: "#/components/responses/Error" }
        "422": { $ref: "#/components/responses/Error" }
  /v1/scene:
    post:
      summary: Segment a frame (the table and the objects on it) and recognise every object.
      description: |
        The body is a frame: an organized PCD, an unorganized PCD or a PLY cloud
        (std-adapter/src/scene/). The frame is kept as a recent item; its preview outlines
        every object.
      requestBody: { $ref: "#/components/requestBodies/Cloud" }
      responses:
        "200":
          description: The frame as an item.
          content:
            application/json:
              schema: { $ref: "#/components/schemas/Item" }
        "400": { $ref: "#/components/responses/Error" }
        "413": { $ref: "#/components/responses/Error" }
  /v1/categories/{name}:
    delete:
      summary: Forget a category and all its instances (saved before the answer).
      parameters:
        - { name: name, in: path, required: true, schema: { type: string } }
      responses:
        "200": { $ref: "#/components/responses/Change" }
        "404": { $ref: "#/components/responses/Error" }
  /v1/categories/{name}/rename:
    post:
      summary: Rename a category (saved before the answer).
      parameters:
        - { name: name, in: path, required: true, schema: { type: string } }
        - { name: to, in: query, required: true, schema: { type: string } }
      responses:
        "200": { $ref: "#/components/responses/Change" }
        "400": { $ref: "#/components/responses/Error" }
        "404": { $ref: "#/components/responses/Error" }
        "409": { $ref: "#/components/responses/Error" }
  /v1/recent:
    get:
      summary: The recent items (last 8 views and frames) and the last 20 questions and answers, newest first.
      responses:
        "200":
          description: Recent items and history.
          content:
            application/json:
              schema:
                type: object
                properties:
                  items: { type: array, items: { $ref: "#/components/schemas/Item" } }
                  history:
                    type: array
                    items:
                      type: object
                      properties:
                        seq: { type: integer }
                        question: { type: string }
                        answer: { type: string }
  /v1/items/{id}:
    get:
      summary: One recent item.
      parameters: [ { $ref: "#/components/parameters/ItemPath" } ]
      responses:
        "200":
          description: The item.
          content:
            application/json:
              schema: { $ref: "#/components/schemas/Item" }
        "404": { $ref: "#/components/responses/Error" }
  /v1/items/{id}/recognize:
    post:
      summary: Ask about every object of a recent item again (the answers after a lesson).
      parameters: [ { $ref: "#/components/parameters/ItemPath" } ]
      responses:
        "200":
          description: The item with new answers.
          content:
            application/json:
              schema: { $ref: "#/components/schemas/Item" }
        "404": { $ref: "#/components/responses/Error" }
  /v1/items/{id}/preview.png:
    get:
      summary: The item's preview; `bbox` of each object is in its pixels.
      parameters: [ { $ref: "#/components/parameters/ItemPath" } ]
      responses:
        "200":
          description: PNG.
          content:
            image/png: {}
        "404": { $ref: "#/components/responses/Error" }
  /v1/events:
    get:
      summary: Server-sent events, one JSON object per `data:` line.
      description: "`{\"event\":\"item\",\"id\":N}` (a new view or frame), `{\"event\":\"memory\"}` (the memory changed), `{\"event\":\"history\"}`."
      responses:
        "200":
          description: An endless event stream.
          content:
            text/event-stream: {}
  /:
    get:
      summary: The teaching page (HTML; /app.js and /style.css are its assets).
      responses:
        "200":
          description: HTML.
components:
  securitySchemes:
    bearer: { type: http, scheme: bearer }
  parameters:
    Label: { name: label, in: query, required: true, description: the category (not `unknown`, no control characters, at most 48 bytes), schema: { type: string } }
    Item: { name: item, in: query, required: false, description: a recent item's id instead of a body, schema: { type: integer } }
    Object: { name: object, in: query, required: false, description: the item's object (1-based; default 1), schema: { type: integer } }
    ItemPath: { name: id, in: path, required: true, schema: { type: integer } }
  requestBodies:
    Cloud:
      required: true
      description: A PCD (any version and encoding) or PLY file, at most `--max-body` bytes (64 MiB) and 2 000 000 points.
      content:
        application/octet-stream: { schema: { type: string, format: binary } }
    OptionalCloud:
      required: false
      description: The view, unless `item` names a recent one.
      content:
        application/octet-stream: { schema: { type: string, format: binary } }
  responses:
    Error:
      description: What is wrong with the request (4xx) or the service (5xx); nothing changed.
      content:
        application/json:
          schema:
            type: object
            required: [error]
            properties:
              error: { type: string }
    Change:
      description: The change is on disk.
      content:
        application/json:
          schema:
            type: object
            properties:
              done: { type: string, enum: [taught, corrected, forgot, renamed] }
              label: { type: string }
              instances: { type: integer, description: instances added or removed over all members }
              version: { type: integer }
              downsampled: { type: string, nullable: true }
  schemas:
    Recognition:
      type: object
      description: One shape for `lense recognize --json`, `lense scene` and the service (std-adapter/src/agent/recognition.rs).
      properties:
        label: { type: string, nullable: true, description: null for unknown }
        votes: { type: integer, description: members that voted for the winner }
        distance: { type: number, description: smallest distance among the winner's voters }
        nearest: { type: string, nullable: true, description: "the category the evidence points to, also when label is null (unknown)" }
        novelty: { type: number, nullable: true, description: "distance in units of the members' unknown thresholds (geometric mean over the members); above 1 the answer is unknown" }
        members:
          type: array
          items:
            type: object
            properties:
              member: { type: string, example: good }
              label: { type: string, nullable: true }
              votes: { type: integer }
              distance: { type: number }
              nearest: { type: string, nullable: true }
              novelty: { type: number, nullable: true }
        new_category: { type: string, nullable: true, description: self-supervised mode only }
    Item:
      type: object
      properties:
        id: { type: integer }
        kind: { type: string, enum: [view, frame] }
        size: { type: array, items: { type: integer }, description: preview width and height }
        objects:
          type: array
          items:
            type: object
            properties:
              index: { type: integer }
              points: { type: integer }
              bbox: { type: array, items: { type: integer }, description: "[left, top, right, bottom] in preview pixels" }
              recognition: { $ref: "#/components/schemas/Recognition" }
              downsampled: { type: string, nullable: true }
    Memory:
      type: object
      properties:
        memory: { type: string, description: the memory file's name }
        version: { type: integer }
        fusion: { type: string, enum: [vote, accuracy, distance] }
        self_supervised: { type: boolean }
        members:
          type: array
          items:
            type: object
            properties:
              member: { type: string, description: "short label, as in recognitions (good, deep#2)" }
              representation: { type: string, description: the full specification as saved }
              dim: { type: integer }
              k: { type: integer }
              distance: { type: string }
              unknown: { type: string, description: "auto, midpoint, off or a fixed distance" }
              calibrated_threshold: { type: number, nullable: true, description: the threshold auto gives now }
              quantization: { type: string, enum: [off, u16, u8], description: how the instances are stored }
              instance_bytes: { type: integer, description: bytes the stored instances take }
              instances: { type: integer }
        categories:
          type: array
          items:
            type: object
            properties:
              name: { type: string }
              instances: { type: array, items: { type: integer }, description: per member, in member order }
