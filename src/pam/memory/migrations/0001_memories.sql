-- Memories, their immutable versions and the feedback people give, as in the SQLite store.
CREATE TABLE memories (
    id        BIGSERIAL PRIMARY KEY,
    user_name TEXT NOT NULL,
    name      TEXT NOT NULL,
    kind      TEXT NOT NULL CHECK (kind IN ('fsm', 'list')),
    latest    INTEGER NOT NULL CHECK (latest >= 1),
    UNIQUE (user_name, name)
);
CREATE TABLE versions (
    memory_id  BIGINT NOT NULL REFERENCES memories(id) ON DELETE CASCADE,
    version    INTEGER NOT NULL CHECK (version >= 1),
    author     TEXT NOT NULL CHECK (author IN ('reflector', 'person', 'import')),
    reason     TEXT NOT NULL,
    created_at TIMESTAMPTZ NOT NULL,
    body       JSONB NOT NULL,
    PRIMARY KEY (memory_id, version)
);
CREATE FUNCTION pam_refuse_update() RETURNS trigger LANGUAGE plpgsql AS $$
BEGIN
    RAISE EXCEPTION '% rows are immutable', TG_TABLE_NAME;
END $$;
CREATE TRIGGER versions_are_immutable BEFORE UPDATE ON versions
    FOR EACH ROW EXECUTE FUNCTION pam_refuse_update();
CREATE TABLE feedback (
    id         BIGSERIAL PRIMARY KEY,
    user_name  TEXT NOT NULL,
    name       TEXT NOT NULL,
    day        INTEGER NOT NULL CHECK (day >= 1),
    author     TEXT NOT NULL CHECK (author IN ('reflector', 'person', 'import')),
    created_at TIMESTAMPTZ NOT NULL,
    text       TEXT NOT NULL
);
CREATE INDEX feedback_by_day ON feedback (user_name, name, day);
CREATE TRIGGER feedback_is_immutable BEFORE UPDATE ON feedback
    FOR EACH ROW EXECUTE FUNCTION pam_refuse_update();
