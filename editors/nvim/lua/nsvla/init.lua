-- The nsvlac language server for .nsv buffers in Neovim (0.7 or later).
--
--   require('nsvla').setup({
--     cmd = { 'nsvlac', 'lsp', '--stdio' },  -- the default; or the binary's absolute path
--     on_attach = function(client, bufnr) ... end,  -- optional, e.g. key maps
--   })
--
-- One client per root directory (the nearest parent holding `.git`, `Cargo.toml` or
-- `.nsvla`, else the file's directory); every .nsv buffer, those already open included, is
-- attached to it. Diagnostics, code actions (quick fixes), hover, definition, references,
-- rename, document symbols and formatting then work through Neovim's built-in client
-- (`vim.diagnostic`, `vim.lsp.buf.*`).
local M = {}

M.config = {
  cmd = { 'nsvlac', 'lsp', '--stdio' },
  root_markers = { '.git', 'Cargo.toml', '.nsvla' },
  on_attach = nil,
  capabilities = nil,
}

local clients = {} -- root directory -> client id

local function root_of(bufnr)
  local name = vim.api.nvim_buf_get_name(bufnr)
  local dir = vim.fn.fnamemodify(name, ':p:h')
  local found = vim.fs and vim.fs.find and vim.fs.find(M.config.root_markers, { path = dir, upward = true })[1]
  if not found then
    for _, marker in ipairs(M.config.root_markers) do
      local hit = vim.fn.finddir(marker, dir .. ';')
      if hit == '' then
        hit = vim.fn.findfile(marker, dir .. ';')
      end
      if hit ~= '' then
        found = vim.fn.fnamemodify(hit, ':p')
        break
      end
    end
  end
  if found then
    return vim.fn.fnamemodify(found:gsub('/$', ''), ':h')
  end
  return dir
end

--- Attach the server to buffer `bufnr` (a .nsv buffer), starting it for its root if needed.
function M.attach(bufnr)
  bufnr = bufnr or vim.api.nvim_get_current_buf()
  local root = root_of(bufnr)
  local id = clients[root]
  if id == nil or vim.lsp.get_client_by_id(id) == nil then
    id = vim.lsp.start_client({
      name = 'nsvlac',
      cmd = M.config.cmd,
      root_dir = root,
      on_attach = M.config.on_attach,
      capabilities = M.config.capabilities,
    })
    if id == nil then
      vim.notify('nsvla: could not start ' .. table.concat(M.config.cmd, ' '), vim.log.levels.ERROR)
      return nil
    end
    clients[root] = id
  end
  vim.lsp.buf_attach_client(bufnr, id)
  return id
end

function M.setup(opts)
  M.config = vim.tbl_deep_extend('force', M.config, opts or {})
  local group = vim.api.nvim_create_augroup('nsvla', { clear = true })
  vim.api.nvim_create_autocmd('FileType', {
    group = group,
    pattern = 'nsv',
    callback = function(args)
      M.attach(args.buf)
    end,
  })
  -- Buffers opened before `setup` ran.
  for _, b in ipairs(vim.api.nvim_list_bufs()) do
    if vim.api.nvim_buf_is_loaded(b) and vim.bo[b].filetype == 'nsv' then
      M.attach(b)
    end
  end
end

return M
