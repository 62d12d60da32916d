-- One schema for SQLite and PostgreSQL (../0005_one_schema.sql is the other half), so that one
-- SQL text serves both. Here: the text columns that are sorted or compared as keys sort byte by
-- byte, as SQLite's do, whatever the database's locale (COLLATE "C").

ALTER TABLE users ALTER COLUMN name TYPE TEXT COLLATE "C";
ALTER TABLE sessions ALTER COLUMN user_name TYPE TEXT COLLATE "C";
ALTER TABLE observatories ALTER COLUMN code TYPE TEXT COLLATE "C";
ALTER TABLE instruments ALTER COLUMN model TYPE TEXT COLLATE "C";
ALTER TABLE archive_tokens ALTER COLUMN name TYPE TEXT COLLATE "C";
